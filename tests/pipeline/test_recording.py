import hashlib
import json
import shutil

import numpy as np
import pytest

from pipeline.record.collect import collect, episode_filename, shard_indices
from pipeline.record.mcap_io import CorruptRecordingError, read_episode, write_episode
from pipeline.record.preview import write_contact_sheet
from pipeline.sim.constraints import CONSTRAINT_DIM, constraint_names
from pipeline.teleop.demo import run_demonstration


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_mcap_round_trip_preserves_the_demonstration(tmp_path, world_config, teleop_config):
    demo = run_demonstration(world_config, teleop_config, seed=5, episode_index=2)
    path = tmp_path / "ep.mcap"
    write_episode(path, demo, world_config, teleop_config)
    record = read_episode(path)
    H = teleop_config.horizon_steps
    np.testing.assert_array_equal(record.commands, demo.commands)  # tau, exactly
    np.testing.assert_array_equal(record.joint_positions, demo.joint_positions)
    np.testing.assert_allclose(record.times_s, demo.times_s, atol=1e-9)
    assert record.commands.shape == (H, 12) and len(record.jpeg_frames) == H
    assert np.abs(record.frame(0).astype(int) - demo.frames[0]).mean() < 3.0  # JPEG, near-lossless
    np.testing.assert_allclose(record.audio, demo.audio, atol=1.0 / 32767 + 1e-6)
    assert [e.to_dict() for e in record.events] == [e.to_dict() for e in demo.events]
    meta = record.meta
    assert meta["target_note"] == demo.plan.notes[0].pitch and meta["plan"]["notes"][0]["hand"] == demo.strike.arm
    assert len(meta["constraints"]) == CONSTRAINT_DIM and meta["constraint_names"] == constraint_names()
    assert record.outcome["success"] == demo.outcome.success and record.outcome["reason"] == demo.outcome.reason
    assert meta["world_config"]["rack"]["notes"] == list(world_config.rack.notes)


def test_same_seed_gives_identical_trajectories_and_frames(world_config, teleop_config):
    a = run_demonstration(world_config, teleop_config, seed=9, episode_index=4)
    b = run_demonstration(world_config, teleop_config, seed=9, episode_index=4)
    c = run_demonstration(world_config, teleop_config, seed=9, episode_index=5)
    np.testing.assert_array_equal(a.commands, b.commands)
    np.testing.assert_array_equal(a.joint_positions, b.joint_positions)
    assert [hashlib.sha256(f.tobytes()).hexdigest() for f in a.frames] == [hashlib.sha256(f.tobytes()).hexdigest() for f in b.frames]
    np.testing.assert_array_equal(a.audio, b.audio)
    assert not np.array_equal(a.commands, c.commands)


def test_collect_writes_valid_episodes_and_a_manifest(collected):
    out, result = collected
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest == result.manifest
    assert manifest["n_episodes"] == 3 and manifest["indices"] == [0, 1, 2]
    for entry in manifest["episodes"]:
        record = read_episode(out / entry["source_file"])
        assert record.meta["episode_index"] == entry["source_index"] and entry["collection_seed"] == record.meta["seed"] == 7
        assert entry == record.summary()  # one flattening for the manifest and the dataset's side table
        assert entry["mode"] == record.meta["strike"]["mode"]
    expert = manifest["expert"]
    assert expert["successes"] == sum(e["expert_success"] for e in manifest["episodes"])
    assert sum(v["n"] for v in expert["per_mode"].values()) == 3
    assert "3 episodes" in result.summary_line() and "demos/s" in result.summary_line()


def test_interrupted_collection_resumes_to_identical_output(collected, tmp_path, world_config, teleop_config):
    reference, _ = collected
    out = tmp_path / "raw"
    shutil.copytree(reference, out)
    (out / episode_filename(1)).unlink()  # never finished
    (out / f".{episode_filename(1)}.abc.partial").write_bytes(b"half-written")  # its temp file
    data = (out / episode_filename(2)).read_bytes()
    (out / episode_filename(2)).write_bytes(data[: len(data) // 2])  # truncated by a crash
    (out / "manifest.json").unlink()
    result = collect(out, range(3), 7, world_config, teleop_config, progress=False)
    assert result.generated == 2 and result.reused == 1
    for i in range(3):
        assert sha(out / episode_filename(i)) == sha(reference / episode_filename(i))
    assert (out / "manifest.json").read_text() == (reference / "manifest.json").read_text()
    assert not list(out.glob(".*.partial"))


def test_a_different_seed_in_the_same_directory_is_refused(collected, tmp_path, world_config, teleop_config):
    reference, _ = collected
    out = tmp_path / "raw"
    shutil.copytree(reference, out)
    with pytest.raises(ValueError, match="seed 7"):
        collect(out, range(3), 8, world_config, teleop_config, progress=False)


@pytest.mark.parametrize(
    "damage, problem",
    [
        (lambda b: b[: len(b) // 3], "truncated|unreadable"),
        (lambda b: b[:4000] + bytes(x ^ 0xFF for x in b[4000:4100]) + b[4100:], "unreadable|CRC|crc"),
        (lambda b: b"not an mcap file at all", "unreadable"),
        (lambda b: b"", "unreadable"),
    ],
)
def test_corrupt_files_are_reported_with_path_and_problem(collected, tmp_path, damage, problem):
    out, _ = collected
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(damage((out / episode_filename(0)).read_bytes()))
    with pytest.raises(CorruptRecordingError, match=problem) as info:
        read_episode(bad)
    assert str(bad) in str(info.value)


def test_missing_file_is_reported(tmp_path):
    with pytest.raises(CorruptRecordingError, match="not found"):
        read_episode(tmp_path / "nope.mcap")


def test_shards_partition_the_episodes():
    blocks = [list(shard_indices(10, k, 3)) for k in range(3)]
    assert sum(blocks, []) == list(range(10))
    with pytest.raises(ValueError):
        shard_indices(10, 3, 3)


def test_contact_sheet(collected, tmp_path):
    import cv2

    out, _ = collected
    png = tmp_path / "sheet.png"
    write_contact_sheet([out / episode_filename(i) for i in range(3)], png, columns=2)
    image = cv2.imread(str(png))
    assert image.shape[0] == 2 * (128 * 2 + 30) and image.shape[1] == 2 * 128 * 2


def test_a_layout_randomised_episode_records_the_rack_it_was_played_on(tmp_path, teleop_config):
    from pipeline.sim.config import LayoutConfig, WorldConfig

    world = WorldConfig(layouts=LayoutConfig(enabled=True))
    demo = run_demonstration(world, teleop_config, 0, 3)  # episode 3 of seed 0 draws a 6-tube rack (D4-B4)
    write_episode(tmp_path / "e.mcap", demo, world, teleop_config)
    meta = read_episode(tmp_path / "e.mcap").meta
    layout = demo.scene.layout
    assert meta["notes"] == list(layout.notes) and len(meta["notes"]) == 6
    assert meta["rack_spacing_m"] == pytest.approx(layout.spacing_m)
    assert meta["scene"]["layout"] == layout.to_dict() and meta["world_config"]["layouts"]["enabled"] is True
    assert len(meta["tube_lengths_m"]) == 6 and 0 <= meta["target_tube"] < 6
