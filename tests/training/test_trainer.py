import csv
import json
import random
import shutil

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from tests.helpers import train_killed_after_checkpoint
from training.policies.contract import TrainingStage
from training.trainer import RUN_INFO, TrainConfig, _lr_lambda, train

SMALL = {
    "action_space": "joints",
    "image_size": 64,
    "swin_dim": 16,
    "dense_growth": 8,
    "model_dim": 32,
    "cond_dim": 32,
    "fusion_dim": 64,
    "horizon": 32,
    "n_action_steps": 32,
}


def weights(path):
    return load_file(str(path / "model" / "model.safetensors"))


def test_training_is_deterministic_and_resumes_exactly(built_dataset, tmp_path, monkeypatch):
    root, _ = built_dataset
    config = TrainConfig(steps=6, batch_size=2, val_every=3, checkpoint_every=3, warmup_steps=2, threads=1, overrides=SMALL)
    a = train(root, tmp_path / "a", config, progress=False)
    random.seed(7), np.random.seed(7)  # as another process would start: its global generators elsewhere
    b = train(root, tmp_path / "b", config, progress=False)
    wa, wb = weights(tmp_path / "a"), weights(tmp_path / "b")
    assert all(torch.equal(wa[k], wb[k]) for k in wa) and a["final_train_loss"] == b["final_train_loss"]
    # every file of the two runs byte-equal, the checkpoint's generator states and metrics.json included
    # (E-057: stages downstream read the folder, so a retrained run must hash as it did)
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*") if p.is_file())
    assert [f for f in files if (tmp_path / "a" / f).read_bytes() != (tmp_path / "b" / f).read_bytes()] == []
    assert (
        a["timing"]["wall_s"] > 0
        and a["timing"]["samples_per_s"] > 0
        and "wall_s" not in json.loads((tmp_path / "a" / "metrics.json").read_text())
    )
    # the same run killed right after its step-3 checkpoint, then started again
    train_killed_after_checkpoint(monkeypatch, 3, root, tmp_path / "c", config, progress=False)
    assert not (tmp_path / "c" / "model").exists()
    resumed = train(root, tmp_path / "c", config, progress=False)
    wc = weights(tmp_path / "c")
    assert all(torch.equal(wa[k], wc[k]) for k in wa) and resumed["final_train_loss"] == a["final_train_loss"]
    rows = list(csv.DictReader((tmp_path / "c" / "curve.csv").read_text().splitlines()))
    assert [int(r["step"]) for r in rows] == list(range(1, 7)) and rows[2]["val_loss"] != ""
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert metrics["train_samples"] == {"keyframe": len(json.loads((root / "meta" / "splits.json").read_text())["episodes"]["train"])}
    assert (tmp_path / "a" / "checkpoints" / "step_0000006" / "training_state" / "optimizer_state.safetensors").exists()
    assert sorted(p.name for p in (tmp_path / "c" / "checkpoints").iterdir()) == ["last.json", "step_0000006"]  # the newest only
    # the saved model says which optimizer and schedule ran, and the curve's learning rates are that schedule
    info = json.loads((tmp_path / "a" / "model" / RUN_INFO).read_text())
    peak = info["optimizer"]["lr"]
    assert (
        info["optimizer"]["name"] == "adamw"
        and info["optimizer"]["grad_clip_norm"] == 10.0
        and info["optimizer"]["impl"] == config.adamw_impl
    )
    assert {k: info["lr_schedule"][k] for k in ("warmup_steps", "steps", "floor")} == {"warmup_steps": 2, "steps": 6, "floor": 0.05}
    expected = _lr_lambda(2, 6, tuple(TrainingStage(**s) for s in info["stages"]))
    assert [float(r["lr"]) for r in rows] == pytest.approx([peak * expected(step) for step in range(1, 7)], rel=1e-9)


def test_train_percent_trains_on_nested_first_shares_of_the_train_split(built_dataset, tmp_path):
    from training.data import SegmentSamples, subset_size

    assert [subset_size(815, p) for p in (25, 50, 100)] == [204, 408, 815] and subset_size(3, 1) == 1
    with pytest.raises(ValueError, match=r"percent must be in \[1, 100\]"):
        subset_size(10, 0)
    with pytest.raises(ValueError, match="train.train_percent"):
        TrainConfig(train_percent=101)
    root = tmp_path / "chime"  # the built dataset with all three episodes in the train split
    shutil.copytree(built_dataset[0], root)
    splits = json.loads((root / "meta" / "splits.json").read_text())
    splits["episodes"] = {"train": [0, 1, 2], "val": [], "test": []}
    (root / "meta" / "splits.json").write_text(json.dumps(splits))
    full = SegmentSamples(root, "train", 32, "keyframe")
    assert [SegmentSamples(root, "train", 32, "keyframe", percent=p).indices for p in (1, 50, 100)] == [
        full.indices[:1],
        full.indices[:2],
        full.indices,
    ]
    metrics = train(
        root,
        tmp_path / "half",
        TrainConfig(steps=1, batch_size=2, val_every=1, checkpoint_every=1, threads=1, train_percent=50, overrides=SMALL),
        progress=False,
    )
    assert metrics["train_samples"] == {"keyframe": 2}


@pytest.mark.heavy
def test_gmp_overfits_a_tiny_real_dataset(built_dataset, tmp_path):
    root, _ = built_dataset
    config = TrainConfig(
        steps=150,
        batch_size=4,
        val_every=150,
        checkpoint_every=150,
        warmup_steps=10,
        threads=2,
        overrides={**SMALL, "optimizer_lr": 2e-3, "optimizer_weight_decay": 0.0},
    )
    train(root, tmp_path / "fit", config, progress=False)
    rows = list(csv.DictReader((tmp_path / "fit" / "curve.csv").read_text().splitlines()))
    first = sum(float(r["train_loss"]) for r in rows[:5]) / 5
    last = sum(float(r["train_loss"]) for r in rows[-5:]) / 5
    assert last < first - 1.0, (first, last)  # the mixture's NLL per dim drops by > 1 nat


def test_bad_training_options_are_rejected(built_dataset, tmp_path):
    with pytest.raises(ValueError, match="train.steps"):
        TrainConfig(steps=0)
    with pytest.raises(ValueError, match="unknown gmp config field"):
        train(built_dataset[0], tmp_path / "x", TrainConfig(steps=1, overrides={"num_heads_typo": 3}), progress=False)
    with pytest.raises(ValueError, match="unknown policy"):
        train(built_dataset[0], tmp_path / "x", TrainConfig(policy="gpt", steps=1), progress=False)


def test_training_without_a_val_scene_still_works(built_dataset, tmp_path, capsys):
    import json as _json

    root = tmp_path / "ds"
    shutil.copytree(built_dataset[0], root)
    splits_path = root / "meta" / "splits.json"
    splits = _json.loads(splits_path.read_text())
    splits["episodes"]["train"] += splits["episodes"]["val"]
    splits["episodes"]["val"] = []
    splits_path.write_text(_json.dumps(splits))
    metrics = train(
        root,
        tmp_path / "out",
        TrainConfig(steps=2, batch_size=2, val_every=1, checkpoint_every=2, threads=1, overrides=SMALL),
        progress=False,
    )
    assert metrics["final_val_loss"] is None and metrics["val_samples"] == 0
    assert "split 'val' is empty; training without validation loss" in capsys.readouterr().err


def test_augment_moves_frames_and_leaves_pad_masks_and_state_alone():
    from training.trainer import augment

    batch = {
        "observation.images.ego": torch.rand(2, 1, 3, 16, 16),
        "observation.images.ego_is_pad": torch.zeros(2, 1, dtype=torch.bool),
        "observation.state": torch.rand(2, 1, 12),
    }
    out = augment(batch, TrainConfig(image_shift_px=2), step=5)
    assert not torch.equal(out["observation.images.ego"], batch["observation.images.ego"])
    assert (
        out["observation.images.ego_is_pad"] is batch["observation.images.ego_is_pad"]
        and out["observation.state"] is batch["observation.state"]
    )
    assert torch.equal(out["observation.images.ego"], augment(batch, TrainConfig(image_shift_px=2), step=5)["observation.images.ego"])


def test_random_shift_translates_each_sample_and_is_reproducible():
    from training.augment import random_shift

    images = torch.rand(4, 3, 16, 16)
    a = random_shift(images, 3, torch.Generator().manual_seed(1))
    assert a.shape == images.shape and torch.equal(a, random_shift(images, 3, torch.Generator().manual_seed(1)))
    assert not torch.equal(a, random_shift(images, 3, torch.Generator().manual_seed(2)))
    for i in range(4):  # the centre of every shifted frame is the original moved by one integer offset within +-3 px
        matches = [
            (dy, dx)
            for dy in range(-3, 4)
            for dx in range(-3, 4)
            if torch.equal(a[i, :, 4:12, 4:12], images[i, :, 4 + dy : 12 + dy, 4 + dx : 12 + dx])
        ]
        assert len(matches) == 1
    timed = torch.rand(2, 2, 3, 16, 16)  # (B, T, C, H, W): both steps of a sample move together
    shifted = random_shift(timed, 2, torch.Generator().manual_seed(0))
    offsets = [
        [
            (dy, dx)
            for dy in range(-2, 3)
            for dx in range(-2, 3)
            if torch.equal(shifted[0, t, :, 3:13, 3:13], timed[0, t, :, 3 + dy : 13 + dy, 3 + dx : 13 + dx])
        ]
        for t in range(2)
    ]
    assert offsets[0] == offsets[1] and len(offsets[0]) == 1
    assert random_shift(images, 0, torch.Generator()) is images
    with pytest.raises(ValueError, match="pad must be >= 0"):
        random_shift(images, -1, torch.Generator())
    with pytest.raises(ValueError, match="image_shift_px must be >= 0"):
        TrainConfig(image_shift_px=-2)


def test_random_brightness_scales_each_sample_by_one_gain_in_range_and_leaves_the_shifts_as_they_were():
    from training.augment import random_brightness
    from training.trainer import augment

    timed = torch.rand(5, 2, 3, 8, 8) * 0.5  # (B, T, C, H, W) in [0, 0.5]: gains up to 2 stay below 1
    out = random_brightness(timed, 0.4, 2.0, torch.Generator().manual_seed(3))
    gains = out / timed
    for i in range(5):  # one gain a sample, over its time steps and pixels, within the range
        assert torch.allclose(gains[i], gains[i].flatten()[0].expand_as(gains[i]), rtol=1e-5) and 0.4 <= float(gains[i].flatten()[0]) <= 2.0
    assert len({round(float(g.flatten()[0]), 6) for g in gains}) == 5
    assert float(random_brightness(torch.full((1, 3, 2, 2), 0.8), 1.5, 1.5, torch.Generator()).max()) == 1.0  # clipped to [0, 1]
    assert random_brightness(timed, 1.0, 1.0, torch.Generator()) is timed
    frames = {"observation.images.ego": torch.rand(2, 3, 16, 16)}
    shifted = augment(frames, TrainConfig(image_shift_px=2), step=5)["observation.images.ego"]
    both = augment(frames, TrainConfig(image_shift_px=2, image_brightness=(0.5, 0.9)), step=5)["observation.images.ego"]
    ratio = both / shifted.clamp_min(1e-6)
    assert all(0.5 - 1e-4 <= float(ratio[i].median()) <= 0.9 + 1e-4 for i in range(2))  # the same shifts, then a gain
    with pytest.raises(ValueError, match="image_brightness must be"):
        TrainConfig(image_brightness=(0.9, 0.5))


def test_shift_augmented_training_is_deterministic_and_changes_the_run(built_dataset, tmp_path):
    root, _ = built_dataset
    config = TrainConfig(
        steps=3, batch_size=2, val_every=3, checkpoint_every=3, warmup_steps=1, threads=1, overrides=SMALL, image_shift_px=4
    )
    train(root, tmp_path / "a", config, progress=False)
    train(root, tmp_path / "b", config, progress=False)
    train(root, tmp_path / "plain", TrainConfig(**{**config.__dict__, "image_shift_px": 0}), progress=False)
    wa, wb, wp = weights(tmp_path / "a"), weights(tmp_path / "b"), weights(tmp_path / "plain")
    assert all(torch.equal(wa[k], wb[k]) for k in wa)
    assert not all(torch.equal(wa[k], wp[k]) for k in wa)


def test_bf16_training_runs_the_encoder_in_bf16_and_the_head_in_fp32(built_dataset, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.data import SegmentSamples
    from training.trainer import autocast, build_policy, preprocess

    root, _ = built_dataset
    config = TrainConfig(
        steps=3, batch_size=2, val_every=3, checkpoint_every=3, warmup_steps=1, threads=1, overrides=SMALL, precision="bf16"
    )
    policy, pre, _, policy_config = build_policy(config, LeRobotDatasetMetadata("copolicy/chime", root=root))
    seen = {}
    policy.encoder.register_forward_hook(lambda m, i, o: seen.__setitem__("encoder", o.dtype))
    policy.head.means.register_forward_hook(lambda m, i, o: seen.__setitem__("head", o.dtype))
    batch = preprocess(pre, SegmentSamples(root, "train", policy_config.horizon, "keyframe").batch([0, 1]))
    with autocast(config):
        loss, _ = policy.forward(batch)
    assert seen == {"encoder": torch.bfloat16, "head": torch.float32} and loss.dtype == torch.float32
    policy.forward(batch)
    assert seen == {"encoder": torch.float32, "head": torch.float32}  # outside autocast (validation, inference): fp32
    a = train(root, tmp_path / "a", config, progress=False)
    train(root, tmp_path / "b", config, progress=False)
    train(root, tmp_path / "fp32", TrainConfig(**{**config.__dict__, "precision": "fp32"}), progress=False)
    wa, wb, w32 = weights(tmp_path / "a"), weights(tmp_path / "b"), weights(tmp_path / "fp32")
    assert all(torch.equal(wa[k], wb[k]) for k in wa) and all(v.dtype == torch.float32 for v in wa.values() if v.is_floating_point())
    assert not all(torch.equal(wa[k], w32[k]) for k in wa)
    assert a["precision"] == "bf16" and torch.isfinite(torch.tensor(a["final_val_loss"]))
    with pytest.raises(ValueError, match="train.precision must be one of"):
        TrainConfig(precision="fp16")


@pytest.mark.parametrize("avx512_bf16, amx, expected", [(False, False, "fp32"), (True, False, "bf16"), (False, True, "bf16")])
def test_auto_precision_uses_bf16_only_where_the_cpu_computes_it_natively(monkeypatch, avx512_bf16, amx, expected):
    from training.trainer import autocast, resolved_precision

    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16)
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: amx)
    config = TrainConfig(precision="auto")
    assert resolved_precision(config) == expected
    with autocast(config):
        assert torch.is_autocast_enabled("cpu") == (expected == "bf16")
    for explicit in ("fp32", "bf16"):  # an explicit choice is kept whatever the CPU
        assert resolved_precision(TrainConfig(precision=explicit)) == explicit


def test_every_adamw_path_makes_the_same_update_and_a_resumed_state_keeps_the_chosen_path():
    from training.config import ADAMW_IMPLS
    from training.policies.contract import TrainerPresetsMixin
    from training.trainer import make_optimizer, set_adamw_impl

    class Hyper(TrainerPresetsMixin):  # a policy config's optimizer fields, nothing else
        optimizer_lr, optimizer_weight_decay = 1e-3, 1e-2

    hyper = Hyper()
    inputs = torch.randn(32, 6, generator=torch.Generator().manual_seed(0))
    weights = {}
    for impl in ADAMW_IMPLS:
        torch.manual_seed(0)
        model = torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.GELU(), torch.nn.Linear(16, 3))
        optimizer = make_optimizer(model, hyper, impl)
        for _ in range(5):
            optimizer.zero_grad()
            model(inputs).square().mean().backward()
            optimizer.step()
        weights[impl] = torch.cat([p.detach().flatten() for p in model.parameters()])
    for impl in ADAMW_IMPLS[1:]:
        torch.testing.assert_close(weights[impl], weights["loop"], rtol=1e-5, atol=1e-6)
    torch.manual_seed(0)
    initial = torch.cat(
        [p.detach().flatten() for p in torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.GELU(), torch.nn.Linear(16, 3)).parameters()]
    )
    assert (weights["loop"] - initial).abs().max() > 1e-3  # the five steps moved the weights

    saved = make_optimizer(model, hyper, "loop").state_dict()
    resumed = make_optimizer(model, hyper, "foreach")
    resumed.load_state_dict(saved)
    assert resumed.param_groups[0]["foreach"] is False  # the saved path came back with the state
    set_adamw_impl(resumed, "foreach")
    assert resumed.param_groups[0]["foreach"] is True


def test_a_run_whose_output_was_removed_resumes_from_the_checkpoint_kept_in_its_store(built_dataset, tmp_path, monkeypatch):
    root, _ = built_dataset
    config = TrainConfig(steps=6, batch_size=2, val_every=3, checkpoint_every=2, warmup_steps=2, threads=1, overrides=SMALL)
    train(root, tmp_path / "whole", config, progress=False)
    store = tmp_path / "store"
    # killed right after its step-4 checkpoint, before that one was kept: the store holds step 2
    train_killed_after_checkpoint(monkeypatch, 4, root, tmp_path / "cut", config, progress=False, resume_store=store)
    assert json.loads((store / "latest.json").read_text()) == {"dir": "step_0000002"}
    shutil.rmtree(tmp_path / "cut")  # as DVC removes a stage's outputs before running it again
    import training.trainer as trainer

    steps_run, step_once = [], trainer.train_step
    monkeypatch.setattr(trainer, "train_step", lambda run, cfg, step, stage: steps_run.append(step) or step_once(run, cfg, step, stage))
    train(root, tmp_path / "cut", config, progress=False, resume_store=store)
    assert steps_run == [2, 3, 4, 5]  # from the kept step-2 checkpoint, not from step 0
    whole, resumed = weights(tmp_path / "whole"), weights(tmp_path / "cut")
    assert all(torch.equal(whole[k], resumed[k]) for k in whole)
    assert (tmp_path / "cut" / "curve.csv").read_bytes() == (tmp_path / "whole" / "curve.csv").read_bytes()
    assert json.loads((store / "latest.json").read_text()) == {"dir": "step_0000006"}


def test_copolicy_train_keeps_its_checkpoints_in_the_store_the_runner_names(built_dataset, tmp_path, monkeypatch):
    from copolicy.cli import main
    from infra.resume_store import RESUME_ENV

    root, _ = built_dataset
    params = tmp_path / "params.yaml"
    params.write_text("train: {threads: 1, perception_batch: 0, checkpoint_every: 1, val_every: 2, warmup_steps: 1}\n")
    monkeypatch.setenv(RESUME_ENV, str(tmp_path / "store"))
    argv = ["train", "--policy", "gmp", "--dataset", str(root), "--out", str(tmp_path / "run"), "--steps", "2", "--batch-size", "2"]
    assert main([*argv, "--set", "image_size=64", "--no-progress", "--params", str(params)]) == 0
    assert json.loads((tmp_path / "store" / "latest.json").read_text()) == {"dir": "step_0000002"}
    kept = tmp_path / "store" / "step_0000002"
    assert json.loads((kept / "last.json").read_text())["step"] == 2 and (kept / "step_0000002" / "training_state").is_dir()
