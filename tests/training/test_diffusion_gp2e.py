"""Diffusion Policy (LeRobot's, through the registry) and the GP2E two-stage recipe."""

import csv
import json

import pytest
import torch

from tests.helpers import fit, train_killed_after_checkpoint
from training.policies.contract import TrainingStage
from training.policies.gp2e import GP2EConfig, GP2EPolicy
from training.registry import policy_spec
from training.trainer import TrainConfig, build_policy, train

DIFFUSION_SMALL = {
    "action_space": "joints",
    "horizon": 16,
    "n_action_steps": 16,
    "down_dims": [32, 64],
    "diffusion_step_embed_dim": 32,
    "crop_shape": [64, 64],  # the ResNet-18 on a 64 x 64 centre crop: ~5x cheaper a step than the full 128 x 128 frame
    "crop_is_random": False,
}
GP2E_SMALL = {
    "action_space": "joints",
    "image_size": 64,
    "token_dim": 64,
    "token_layers": 2,
    "fusion_dim": 64,
    "horizon": 16,
    "n_action_steps": 16,
}


def _with_time_axis(batch):
    return {k: (v.unsqueeze(1) if k.startswith("observation") else v) for k, v in batch.items()}


def test_diffusion_trains_samples_a_segment_in_one_call_and_round_trips(chunk_batch, tmp_path):
    meta, batch = chunk_batch
    policy, pre, post, config = build_policy(TrainConfig(policy="diffusion", overrides=DIFFUSION_SMALL), meta)
    assert config.num_inference_steps == 100 and config.noise_scheduler_type == "DDPM" and config.n_obs_steps == 1
    normalised = pre(dict(batch))
    loss, _ = policy.forward(_with_time_axis(normalised))
    assert torch.isfinite(loss)
    loss.backward()
    policy.eval()
    torch.manual_seed(3)
    segment = policy.predict_action_chunk(normalised)  # no time axis needed with one observation step
    assert segment.shape == (4, 16, 12) and segment.abs().max() <= 1.0 + 1e-6  # DDPM clips to the normalised range
    policy.save_pretrained(tmp_path / "dp")
    loaded = type(policy).from_pretrained(tmp_path / "dp")
    loaded.eval()
    torch.manual_seed(3)
    torch.testing.assert_close(loaded.predict_action_chunk(normalised), segment)


def test_ddim10_variant_loads_the_diffusion_weights_with_ten_ddim_steps(chunk_batch, tmp_path):
    from lerobot.configs.policies import PreTrainedConfig

    meta, batch = chunk_batch
    policy, pre, _, _ = build_policy(TrainConfig(policy="diffusion", overrides=DIFFUSION_SMALL), meta)
    policy.save_pretrained(tmp_path / "dp")
    spec = policy_spec("diffusion_ddim10")
    assert spec.trained_as == "diffusion"
    config = PreTrainedConfig.from_pretrained(tmp_path / "dp")
    for key, value in spec.inference_overrides.items():
        setattr(config, key, value)
    fast = type(policy).from_pretrained(tmp_path / "dp", config=config)
    assert type(fast.diffusion.noise_scheduler).__name__ == "DDIMScheduler" and fast.diffusion.num_inference_steps == 10
    assert all(torch.equal(a, b) for a, b in zip(fast.state_dict().values(), policy.state_dict().values()))
    fast.eval()
    assert fast.predict_action_chunk(pre(dict(batch))).shape == (4, 16, 12)


def test_diffusion_trains_through_copolicy_train_in_chunk_mode(built_dataset, tmp_path):
    root, _ = built_dataset
    config = TrainConfig(
        policy="diffusion",
        steps=2,
        batch_size=2,
        val_every=2,
        checkpoint_every=2,
        threads=1,
        overrides={**DIFFUSION_SMALL, "mode": "chunk", "n_action_steps": 8},
    )
    metrics = train(root, tmp_path / "dp", config, progress=False)
    info = json.loads((tmp_path / "dp" / "model" / "copolicy_policy.json").read_text())
    assert metrics["mode"] == "chunk" == info["mode"] and info["policy"] == "diffusion"
    assert metrics["train_samples"]["chunk"] > 2 * len(json.loads((root / "meta" / "splits.json").read_text())["episodes"]["train"])


def test_gp2e_schedule_pretrains_on_chunks_then_finetunes_on_keyframes():
    config = GP2EConfig(device="cpu")
    stages = config.training_stages(300)
    assert stages == (TrainingStage("pretrain", 0, "chunk"), TrainingStage("finetune", 150, "keyframe", 0.3, ("stem.",)))
    assert config.training_stages(1) == (TrainingStage("finetune", 0, "keyframe", 0.3, ("stem.",)),)
    assert GP2EConfig(device="cpu", pretrain_fraction=0.0).training_stages(10)[0].name == "finetune"


def test_gp2e_two_stage_training_freezes_the_stem_in_finetuning(built_dataset, tmp_path, monkeypatch):
    from safetensors.torch import load_file

    root, _ = built_dataset
    config = TrainConfig(
        policy="gp2e", steps=4, batch_size=2, val_every=2, checkpoint_every=2, warmup_steps=1, threads=1, overrides=GP2E_SMALL
    )
    train_killed_after_checkpoint(monkeypatch, 2, root, tmp_path / "g", config, progress=False)  # stopped at the end of pre-training
    after_pretrain = load_file(str(tmp_path / "g" / "checkpoints" / "step_0000002" / "pretrained_model" / "model.safetensors"))
    metrics = train(root, tmp_path / "g", config, progress=False)  # resumed into fine-tuning
    assert metrics["stages"] == ["pretrain", "finetune"] and set(metrics["train_samples"]) == {"chunk", "keyframe"}
    final = load_file(str(tmp_path / "g" / "model" / "model.safetensors"))
    stem = [k for k in final if k.startswith("stem.")]
    assert stem and all(torch.equal(after_pretrain[k], final[k]) for k in stem)  # frozen in stage 2
    assert not all(torch.equal(after_pretrain[k], final[k]) for k in final if k.startswith("transformer."))
    rows = list(csv.DictReader((tmp_path / "g" / "curve.csv").read_text().splitlines()))
    assert float(rows[2]["lr"]) < float(rows[1]["lr"])  # fine-tuning runs at finetune_lr_scale x the schedule


def test_gp2e_overfits_four_real_samples_and_round_trips(chunk_batch, tmp_path):
    meta, batch = chunk_batch
    policy, pre, _, _ = build_policy(TrainConfig(policy="gp2e", overrides=GP2E_SMALL), meta)
    normalised = pre(dict(batch))
    losses = fit(policy, normalised, 120)
    assert losses[-1] < 0.2 * losses[0], (losses[0], losses[-1])
    policy.eval()
    chunk = policy.predict_action_chunk(normalised)
    policy.save_pretrained(tmp_path / "g")
    loaded = GP2EPolicy.from_pretrained(tmp_path / "g")
    loaded.eval()
    torch.testing.assert_close(loaded.predict_action_chunk(normalised), chunk)


@pytest.mark.parametrize(
    "bad, message",
    [
        ({"pretrain_fraction": 1.0}, "pretrain_fraction"),
        ({"pretrain_mode": "x"}, "gp2e.pretrain_mode"),
        ({"image_size": 100}, "multiple of 8"),
        ({"finetune_lr_scale": 0.0}, "finetune_lr_scale"),
    ],
)
def test_bad_gp2e_configs_are_rejected(bad, message):
    with pytest.raises(ValueError, match=message):
        GP2EConfig(device="cpu", **bad)


def test_a_bad_mode_is_rejected_for_any_policy(chunk_batch):
    with pytest.raises(ValueError, match="--set mode"):
        build_policy(TrainConfig(policy="diffusion", overrides={"mode": "sometimes"}), chunk_batch[0])
    with pytest.raises(ValueError, match="mode 'refine' re-renders a strike"):  # the representation ablation predicts joint segments
        build_policy(TrainConfig(policy="diffusion_joints", overrides={"mode": "refine"}), chunk_batch[0])


@pytest.mark.heavy
def test_diffusion_learns_four_real_samples(chunk_batch):
    """The denoiser's epsilon loss on four real samples falls, both along training and at fixed
    (seeded) noise and timesteps. (A full overfit takes thousands of steps; this is 150.)"""
    meta, batch = chunk_batch
    torch.manual_seed(0)
    policy, pre, _, _ = build_policy(TrainConfig(policy="diffusion", overrides=DIFFUSION_SMALL), meta)
    normalised = _with_time_axis(pre(dict(batch)))

    def fixed_draw_loss() -> float:
        policy.eval()
        torch.manual_seed(5)
        with torch.no_grad():
            loss = policy.forward(normalised)[0].item()
        policy.train()
        return loss

    before = fixed_draw_loss()
    losses = fit(policy, normalised, 150)
    first, last = sum(losses[:10]) / 10, sum(losses[-10:]) / 10
    assert last < 0.85 * first, (first, last)
    assert fixed_draw_loss() < 0.9 * before
