import os
import subprocess
import sys

import pytest
import torch
from lerobot.datasets.utils import dataset_to_policy_features
from torch.distributions import MixtureSameFamily

from training.policies.gmp import GMPConfig, GMPPolicy, make_gmp_pre_post_processors

os.environ.setdefault("HF_HUB_OFFLINE", "1")


def make(meta, **overrides):
    features = dataset_to_policy_features(meta.features)
    inputs = {k: v for k, v in features.items() if k.startswith("observation")}
    outputs = {k: v for k, v in features.items() if k == "action"}
    config = GMPConfig(device="cpu", input_features=inputs, output_features=outputs, horizon=16, n_action_steps=8, **overrides)
    torch.manual_seed(0)
    policy = GMPPolicy(config)
    pre, post = make_gmp_pre_post_processors(config, dataset_stats=meta.stats)
    return policy, pre, post


def test_gmp_trains_and_predicts_a_segment_in_one_call(chunk_batch):
    meta, batch = chunk_batch
    policy, pre, post = make(meta)
    normalised = pre(dict(batch))
    loss, info = policy.forward(normalised)
    assert torch.isfinite(loss) and {"nll_per_dim", "mean_mse"} <= set(info)
    loss.backward()
    assert all(p.grad is not None for p in policy.encoder.parameters() if p.requires_grad)
    policy.eval()
    chunk = policy.predict_action_chunk(normalised)
    assert chunk.shape == (4, 16, 12)
    assert isinstance(policy.distribution(normalised), MixtureSameFamily)
    actions = post(chunk[:, 0])
    assert actions.shape == (4, 12)
    policy.reset()
    first = policy.select_action(normalised)
    assert torch.allclose(first, chunk[:, 0]) and len(policy._queue) == 7  # the rest of n_action_steps=8 is queued


def test_save_load_gives_identical_outputs(chunk_batch, tmp_path):
    meta, batch = chunk_batch
    policy, pre, _ = make(meta)
    policy.eval()
    normalised = pre(dict(batch))
    before = policy.predict_action_chunk(normalised)
    policy.save_pretrained(tmp_path / "gmp")
    assert (tmp_path / "gmp" / "model.safetensors").exists() and (tmp_path / "gmp" / "config.json").exists()
    loaded = GMPPolicy.from_pretrained(tmp_path / "gmp")
    loaded.eval()
    torch.testing.assert_close(loaded.predict_action_chunk(normalised), before)


@pytest.mark.parametrize(
    "ablation", [{"use_swin": False}, {"use_densenet": False}, {"use_gsa": False}, {"head": "mse"}, {"lowrank_rank": 2}]
)
def test_ablations_build_and_run(chunk_batch, ablation):
    meta, batch = chunk_batch
    policy, pre, _ = make(meta, **ablation)
    loss, _ = policy.forward(pre(dict(batch)))
    assert torch.isfinite(loss)
    assert policy.predict_action_chunk(pre(dict(batch))).shape == (4, 16, 12)


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"mode": "streaming"}, "gmp.mode"),
        ({"head": "vae"}, "gmp.head"),
        ({"inference": "median"}, "gmp.inference"),
        ({"num_components": 0}, "num_components"),
        ({"image_size": 100}, "multiple of 32"),
        ({"n_action_steps": 40}, "n_action_steps"),
        ({"use_swin": False, "use_densenet": False}, "at least one"),
    ],
)
def test_bad_configs_are_rejected(bad, message):
    with pytest.raises(ValueError, match=message):
        GMPConfig(device="cpu", **bad)


def test_gmp_trains_through_lerobot_train(built_dataset, tmp_path):
    root, _ = built_dataset
    cmd = [
        os.path.join(os.path.dirname(sys.executable), "lerobot-train"),
        "--dataset.repo_id=copolicy/chime",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        "--policy.discover_packages_path=training.policies.gmp",
        "--policy.type=gmp",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--policy.mode=chunk",
        "--policy.horizon=16",
        "--policy.n_action_steps=8",
        "--steps=2",
        "--batch_size=2",
        "--num_workers=0",
        "--save_checkpoint=true",
        "--save_freq=2",
        "--eval_freq=0",
        "--log_freq=1",
        "--wandb.enable=false",
        f"--output_dir={tmp_path / 'out'}",
    ]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled", "HF_LEROBOT_HOME": str(tmp_path / "home")}
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "step:2" in result.stdout + result.stderr
    checkpoint = tmp_path / "out" / "checkpoints" / "000002" / "pretrained_model"
    assert (checkpoint / "model.safetensors").exists()
    loaded = GMPPolicy.from_pretrained(checkpoint)
    assert loaded.config.type == "gmp" and loaded.config.horizon == 16
