import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pyarrow.parquet as pq
import pytest

from pipeline.dataset.build import SIDE_TABLE, DatasetBuildError, build_dataset
from pipeline.dataset.config import BuildConfig
from pipeline.dataset.info import dataset_info, format_info
from pipeline.dataset.layout import ENV_STATE_DIM, env_state_names
from pipeline.dataset.splits import assign_split
from pipeline.record.collect import episode_filename
from pipeline.record.mcap_io import CorruptRecordingError, read_episode, write_episode
from pipeline.teleop.demo import run_demonstration

os.environ.setdefault("HF_HUB_OFFLINE", "1")


def test_lerobot_loads_the_dataset_with_action_chunks(built_dataset, collected):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root, report = built_dataset
    raw, _ = collected
    side = pq.read_table(root / SIDE_TABLE).to_pylist()
    H = 32
    ds = LeRobotDataset("copolicy/chime", root=root, delta_timestamps={"action": [k / 20 for k in range(H)]}, video_backend="pyav")
    assert ds.num_episodes == 3 and len(ds) == 3 * H == report.frames
    first = ds[0]  # the pre-action frame of episode 0 and its whole segment tau
    assert first["observation.images.ego"].shape == (3, 128, 128)
    assert first["action"].shape == (H, 12) and not first["action_is_pad"].any()
    record = read_episode(raw / side[0]["source_file"])
    np.testing.assert_allclose(first["action"].numpy(), record.commands, atol=1e-6)
    np.testing.assert_allclose(first["observation.state"].numpy(), record.joint_positions[0], atol=1e-6)
    env = first["observation.environment_state"].numpy()
    assert env.shape == (ENV_STATE_DIM,) and env[record.meta["target_tube"]] == 1.0 and env[:8].sum() == 1.0
    np.testing.assert_allclose(env[10:], record.meta["constraints"], atol=1e-6)
    assert first["task"] == f"strike {record.meta['target_note']} with the {record.meta['strike']['arm']} arm"
    image = (first["observation.images.ego"].permute(1, 2, 0).numpy() * 255).astype(int)
    assert np.abs(image - record.frame(0).astype(int)).mean() < 12  # AV1 of a JPEG: close, not exact
    late = ds[H - 4]
    assert late["action_is_pad"].sum() == H - 4  # chunks past the episode end are padded


def test_splits_and_side_table(built_dataset):
    root, report = built_dataset
    info = json.loads((root / "meta" / "info.json").read_text())
    splits = json.loads((root / "meta" / "splits.json").read_text())
    side = pq.read_table(root / SIDE_TABLE).to_pylist()
    assert [r["episode_index"] for r in side] == [0, 1, 2]
    assert sum(report.split_sizes.values()) == 3
    for name, indices in splits["episodes"].items():
        assert [r["episode_index"] for r in side if r["split"] == name] == indices
        if indices:
            assert info["splits"][name] == f"{indices[0]}:{indices[-1] + 1}"
    order = ["train", "val", "test"]
    assert [order.index(r["split"]) for r in side] == sorted(order.index(r["split"]) for r in side)
    assert {"mode", "arm", "scene_json", "expert_success", "velocity"} <= set(side[0])
    assert info["features"]["observation.environment_state"]["names"] == env_state_names()


def test_split_assignment_is_stable_and_proportional():
    fractions = {"train": 0.8, "val": 0.1, "test": 0.1}
    splits = [assign_split(0, i, fractions, 0) for i in range(2000)]
    assert splits == [assign_split(0, i, fractions, 0) for i in range(2000)]
    assert 0.76 < splits.count("train") / 2000 < 0.84
    with pytest.raises(ValueError, match="summing to 1"):
        assign_split(0, 0, {"train": 0.9, "val": 0.2, "test": 0.1}, 0)


def test_stats_keys_are_sorted_at_every_level(built_dataset):
    """LeRobot's `aggregate_stats` collects the keys in a set: unsorted, `meta/stats.json` followed the hash seed (E-057)."""
    root, _ = built_dataset

    def unsorted(node, where="stats"):
        if not isinstance(node, dict):
            return []
        here = [where] if list(node) != sorted(node) else []
        return here + [w for k, v in node.items() for w in unsorted(v, f"{where}.{k}")]

    stats = json.loads((root / "meta" / "stats.json").read_text())
    assert {"observation.state", "action"} <= set(stats) and not unsorted(stats)


def test_dataset_card_and_info(built_dataset):
    root, _ = built_dataset
    card = (root / "README.md").read_text()
    assert card.startswith("---\nlicense: apache-2.0\n") and "- LeRobot" in card and "ground truth" in card
    info = dataset_info(root)
    assert info["episodes"] == 3 and info["frames"] == 96 and info["fps"] == 20
    assert info["features"]["observation.environment_state"]["shape"] == [ENV_STATE_DIM]
    text = format_info(info)
    assert "3 episodes, 96 frames at 20 fps" in text and "modes:" in text and "observation.state.mean" in text


def _raw_copy(collected, tmp_path):
    raw, _ = collected
    copy = tmp_path / "raw"
    shutil.copytree(raw, copy)
    return copy


def test_missing_and_unlisted_sessions_are_errors_and_nothing_is_written(collected, tmp_path):
    raw = _raw_copy(collected, tmp_path)
    out = tmp_path / "ds"
    (raw / episode_filename(1)).unlink()
    with pytest.raises(DatasetBuildError, match=f"{episode_filename(1)}: listed in .*manifest.json but missing"):
        build_dataset(raw, out, progress=False)
    shutil.copy(collected[0] / episode_filename(1), raw / episode_filename(1))
    shutil.copy(raw / episode_filename(1), raw / "stray.mcap")
    with pytest.raises(DatasetBuildError, match="stray.mcap: session is not listed"):
        build_dataset(raw, out, progress=False)
    assert not out.exists() and not list(tmp_path.glob(".ds*"))


def test_a_corrupt_session_names_the_file(collected, tmp_path):
    raw = _raw_copy(collected, tmp_path)
    path = raw / episode_filename(2)
    path.write_bytes(path.read_bytes()[:5000])
    with pytest.raises(CorruptRecordingError, match=episode_filename(2)):
        build_dataset(raw, tmp_path / "ds", progress=False)


def test_out_of_range_action_and_nan_state_are_rejected(collected, tmp_path, world_config, teleop_config):
    raw = _raw_copy(collected, tmp_path)
    demo = run_demonstration(world_config, teleop_config, seed=7, episode_index=0)
    demo.commands[5, 2] = 4.0  # elbow far past its 150 degree limit
    write_episode(raw / episode_filename(0), demo, world_config, teleop_config)
    with pytest.raises(DatasetBuildError, match=r"action\[5\]\[left_j3\] = 4.0000 rad is outside"):
        build_dataset(raw, tmp_path / "ds", progress=False)
    demo = run_demonstration(world_config, teleop_config, seed=7, episode_index=0)
    demo.joint_positions[3, 0] = np.nan
    write_episode(raw / episode_filename(0), demo, world_config, teleop_config)
    with pytest.raises(CorruptRecordingError, match=r"joint_states.position contains NaN"):
        build_dataset(raw, tmp_path / "ds", progress=False)


def test_rebuild_replaces_the_dataset_atomically(collected, tmp_path):
    raw, _ = collected
    out = tmp_path / "ds"
    config = BuildConfig(split_fractions={"train": 1.0, "val": 0.0, "test": 0.0})
    build_dataset(raw, out, config, progress=False)
    (out / "leftover.txt").write_text("from the old build")
    build_dataset(raw, out, replace(config, repo_id="copolicy/other"), progress=False)
    assert not (out / "leftover.txt").exists() and "copolicy/other" in (out / "README.md").read_text()
    assert not list(tmp_path.glob(".ds.*"))


@pytest.mark.heavy
def test_lerobot_train_runs_diffusion_on_the_dataset(built_dataset, tmp_path):
    root, _ = built_dataset
    lerobot_train = os.path.join(os.path.dirname(sys.executable), "lerobot-train")
    cmd = [
        lerobot_train,
        "--dataset.repo_id=copolicy/chime",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        "--policy.type=diffusion",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--policy.down_dims=[32,64,128]",
        "--policy.n_obs_steps=2",
        "--policy.horizon=16",
        "--policy.n_action_steps=8",
        "--steps=2",
        "--batch_size=2",
        "--num_workers=0",
        "--save_checkpoint=false",
        "--eval_freq=0",
        "--log_freq=1",
        "--wandb.enable=false",
        f"--output_dir={tmp_path / 'train'}",
    ]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled", "HF_LEROBOT_HOME": str(tmp_path / "lerobot_home")}
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    log = result.stdout + result.stderr
    assert "step:2" in log and "End of training" in log
