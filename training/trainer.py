"""`copolicy train`: one policy, one seed, on the LeRobot dataset.

AdamW with linear warm-up and cosine decay, optional EMA of the weights, validation loss on the
val split, tqdm progress, a resumable checkpoint (the newest only; policy safetensors + JSON config, processors,
and LeRobot's training state: optimizer and RNG as safetensors), `metrics.json` and a
`curve.csv` DVC can plot. Batches are drawn from a generator seeded by (seed, step), so a run
resumed from a checkpoint continues exactly as an uninterrupted one would; on CPU the result
is deterministic for a seed.
"""

from __future__ import annotations

import csv
import io
import json
import math
import random
import shutil
import sys
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from lerobot.optim.optimizers import AdamWConfig
from tqdm import tqdm

from infra.atomic import atomic_open, atomic_write_json
from infra.outputs import own_output
from infra.resume_store import keep_copy, restore_copy
from training.augment import random_brightness, random_shift
from training.config import TrainConfig
from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY, AUX_TARGET_KEY, EmptySplitError, PerceptionSamples, SegmentSamples
from training.ema import WeightAverage, ema_schedule
from training.policies.contract import TrainingStage, check_policy
from training.policies.processors import constant_features_unscaled
from training.policies.segment_config import MODES
from training.registry import policy_spec

CHECKPOINTS = "checkpoints"
LAST = "last.json"
RUN_INFO = "copolicy_policy.json"  # beside the LeRobot config in every saved model: registry name, mode, stages
TRAINING_ONLY_KEYS = (AUX_POSE_KEY, AUX_CAMERA_KEY, AUX_TARGET_KEY)
ACTION_BATCH_KEY = "action"


LR_FLOOR = 0.05  # the cosine decay's end, a share of the peak learning rate


def _lr_lambda(warmup: int, total: int, stages: tuple[TrainingStage, ...]):
    """Linear warm-up, cosine decay to 5 % of the peak, times the current stage's lr_scale."""

    def f(step: int) -> float:
        scale = stage_at(stages, step).lr_scale
        if step < warmup:
            return scale * (step + 1) / warmup
        progress = (step - warmup) / max(1, total - warmup)
        return scale * (LR_FLOOR + (1.0 - LR_FLOOR) * 0.5 * (1.0 + math.cos(math.pi * min(1.0, progress))))

    return f


def build_policy(config: TrainConfig, meta):
    """(policy, preprocessor, postprocessor, policy config) for the dataset's features and stats.

    `overrides["mode"]` sets the training mode; for a config without a `mode` field (LeRobot's
    DiffusionConfig) the mode is kept by the trainer (`training_mode`) instead of the config."""
    from lerobot.datasets.utils import dataset_to_policy_features

    spec = policy_spec(config.policy)
    config_cls, policy_cls, make_processors = spec.make()
    features = dataset_to_policy_features(meta.features)
    inputs = {k: v for k, v in features.items() if k.startswith("observation")}
    outputs = {k: v for k, v in features.items() if k == "action"}
    fields = set(config_cls.__dataclass_fields__)
    unknown = set(config.overrides) - fields - {"mode"}
    if unknown:
        raise ValueError(f"--set: unknown {config.policy} config field(s) {sorted(unknown)}")
    if config.overrides.get("mode", "keyframe") not in MODES:
        raise ValueError(f"--set mode: expected one of {MODES}, got {config.overrides['mode']!r}")
    values = {k: v for k, v in {**spec.overrides, **spec.inference_overrides, **config.overrides}.items() if k in fields}
    policy_config = config_cls(device=config.device, push_to_hub=False, input_features=inputs, output_features=outputs, **values)
    key = policy_config.action_key
    if key not in features:
        raise ValueError(
            f"{meta.root}: the dataset has no {key!r} feature for {config.policy} (action_space "
            f"{policy_config.action_space!r}); rebuild it with `copolicy build`"
        )
    if policy_config.mode == "refine" and policy_config.action_space != "strike":
        raise ValueError(f"{config.policy}: mode 'refine' re-renders a strike; it needs a strike-space policy")
    policy_config.output_features = {"action": features[key]}  # the learned target is fed to the policy as `action`
    torch.manual_seed(config.seed)
    policy = policy_cls(policy_config).to(config.device)
    check_policy(policy, config.policy)
    pre, post = make_processors(policy_config, dataset_stats=constant_features_unscaled({**meta.stats, "action": meta.stats[key]}))
    return policy, pre, post, policy_config


def stage_at(stages: tuple[TrainingStage, ...], step: int) -> TrainingStage:
    """The training stage in effect at (0-based) `step`."""
    return [s for s in stages if s.start_step <= step][-1]


def _apply_freezing(policy, stage: TrainingStage) -> None:
    for name, parameter in policy.named_parameters():
        parameter.requires_grad_(not any(name.startswith(prefix) for prefix in stage.frozen))


def preprocess(pre, raw: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """`pre(raw)` keeping the training-only targets (e.g. `aux.rack_pose`) that LeRobot's pipeline drops."""
    extras = {k: raw.pop(k) for k in TRAINING_ONLY_KEYS if k in raw}
    batch = pre(raw)
    batch.update({k: v.to(batch[ACTION_BATCH_KEY].device) for k, v in extras.items()})
    return batch


def native_bf16(device: str) -> bool:
    """Whether `device` computes bf16 natively: a CUDA GPU that supports it, or a CPU with
    AVX512-BF16 or AMX tiles. Without them (e.g. an AVX2-only CPU) bf16 autocast is emulated and
    a GMP training step measured ~10x slower than fp32 (E-044)."""
    kind = torch.device(device).type
    if kind == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if kind == "cpu":
        return bool(torch.cpu._is_avx512_bf16_supported() or torch.cpu._is_amx_tile_supported())
    return False


def resolved_precision(config: TrainConfig) -> str:
    """The precision a run uses: `config.precision`, with "auto" -> "bf16" on a device with
    native bf16, else "fp32"."""
    if config.precision != "auto":
        return config.precision
    return "bf16" if native_bf16(config.device) else "fp32"


def autocast(config: TrainConfig):
    """The context the training forward passes run in: bf16 autocast on `config.device` when the
    resolved precision is "bf16" (the weights, optimizer state, heads and losses stay fp32:
    `SegmentPolicyMixin` runs its heads outside autocast), else a no-op."""
    return torch.autocast(torch.device(config.device).type, dtype=torch.bfloat16, enabled=resolved_precision(config) == "bf16")


def perception_batch(samples: PerceptionSamples | None, config: TrainConfig, step: int) -> dict[str, torch.Tensor] | None:
    """Step `step`'s perception-set frames (shifted), or None without a perception set."""
    if samples is None:
        return None
    positions = _batch_positions(len(samples), config.perception_batch, config.seed, step, PERCEPTION_STREAM)
    return augment(samples.batch(positions), config, step, SHIFT_STREAM + PERCEPTION_STREAM)


def step_loss(policy, batch: dict[str, torch.Tensor], perception: dict[str, torch.Tensor] | None, config: TrainConfig) -> torch.Tensor:
    """One step's training loss: the policy's loss on `batch` plus, given a perception batch, its
    read-out losses, under `autocast(config)`."""
    with autocast(config):
        loss, _ = policy.forward(batch)
        if perception is not None:
            loss = loss + policy.perception_loss(perception)[0]
    return loss


def _batch_positions(n: int, batch: int, seed: int, step: int, stream: int = 0) -> list[int]:
    g = torch.Generator().manual_seed(seed * 1_000_003 + step + stream)
    return torch.randint(0, n, (batch,), generator=g).tolist()


PERCEPTION_STREAM, SHIFT_STREAM = 3_333_333, 7_777_777  # offsets of the perception-batch and shift generators
BRIGHTNESS_STREAM = 11_111_111  # the brightness gains' generator, offset from the shifts'


def augment(batch: dict[str, torch.Tensor], config: TrainConfig, step: int, stream: int = SHIFT_STREAM) -> dict[str, torch.Tensor]:
    """The batch with its frames randomly shifted (`image_shift_px`), then scaled in brightness
    (`image_brightness`); both depend only on (seed, step, stream), each from its own generator, so
    a resumed run sees the same ones and turning one on leaves the other's draws as they were. Only
    image tensors (B, [T,] C, H, W) change: LeRobot's `<image key>_is_pad` masks (B, T) stay."""
    low, high = config.image_brightness
    if config.image_shift_px == 0 and low == high == 1.0:
        return batch
    shifts = torch.Generator().manual_seed(config.seed * 1_000_003 + step + stream)
    gains = torch.Generator().manual_seed(config.seed * 1_000_003 + step + stream + BRIGHTNESS_STREAM)
    return {
        k: random_brightness(random_shift(v, config.image_shift_px, shifts), low, high, gains) if _is_frame(k, v) else v
        for k, v in batch.items()
    }


def _set_layout(policy, optimizer, memory_format) -> None:
    """Weights and the optimizer's per-weight state of 4-D (conv) tensors in `memory_format`."""
    policy.to(memory_format=memory_format)
    for state in optimizer.state.values():
        for key, value in state.items():
            if torch.is_tensor(value) and value.ndim == 4:
                state[key] = value.contiguous(memory_format=memory_format)


@contextmanager
def standard_layout(policy, optimizer, channels_last: bool):
    """A region where a channels-last run's weights and optimizer state are in the standard
    layout (safetensors stores contiguous tensors only): checkpoints are written, and resumed
    state is loaded, in the layout every other run uses."""
    if not channels_last:
        yield
        return
    _set_layout(policy, optimizer, torch.contiguous_format)
    try:
        yield
    finally:
        _set_layout(policy, optimizer, torch.channels_last)


def memory_layout(batch: dict[str, torch.Tensor] | None, channels_last: bool) -> dict[str, torch.Tensor] | None:
    """The batch with its frames (B, C, H, W) in channels-last layout when asked (the registry's
    `channels_last`), else unchanged: a layout, not a change of values."""
    if batch is None or not channels_last:
        return batch
    return {k: v.contiguous(memory_format=torch.channels_last) if _is_frame(k, v) and v.ndim == 4 else v for k, v in batch.items()}


def _is_frame(key: str, value: torch.Tensor) -> bool:
    return key.startswith("observation.images") and not key.endswith("_is_pad") and value.ndim in (4, 5)


@torch.no_grad()
def validation_loss(policy, pre, samples: SegmentSamples, config: TrainConfig) -> float:
    """Mean policy loss over `val_batches` fixed batches of the val split, in eval mode without gradients."""
    policy.eval()
    losses = []
    for b in range(config.val_batches):
        positions = [(b * config.batch_size + i) % len(samples) for i in range(config.batch_size)]
        loss, _ = policy.forward(preprocess(pre, samples.batch(positions)))
        losses.append(float(loss))
    policy.train()
    return sum(losses) / len(losses)


_ADAMW_FLAGS = {
    "loop": {"foreach": False, "fused": None},
    "foreach": {"foreach": True, "fused": None},
    "fused": {"foreach": None, "fused": True},
}


def make_optimizer(policy, policy_config, impl: str) -> torch.optim.AdamW:
    """AdamW over `policy`'s weights as the policy config's optimizer preset says (lr, betas, eps,
    weight decay: `TrainerPresetsMixin.get_optimizer_preset`). `impl` (`train.adamw_impl`) picks
    torch's kernel path for the same update: on a CPU torch defaults to "loop" (sqrt, div and add
    per weight tensor), "foreach" runs each op once over all tensors, "fused" one kernel (E-051)."""
    preset = optimizer_preset(policy_config)
    return torch.optim.AdamW(
        policy.parameters(), lr=preset.lr, betas=preset.betas, eps=preset.eps, weight_decay=preset.weight_decay, **_ADAMW_FLAGS[impl]
    )


def optimizer_preset(policy_config) -> AdamWConfig:
    """The policy config's optimizer preset; the trainer runs AdamW only."""
    preset = policy_config.get_optimizer_preset()
    if not isinstance(preset, AdamWConfig):
        raise TypeError(f"{type(policy_config).__name__}.get_optimizer_preset(): the trainer runs AdamW, got {type(preset).__name__}")
    return preset


def schedule_record(config: TrainConfig, policy_config, stages: tuple[TrainingStage, ...]) -> dict:
    """What the optimizer and learning-rate schedule of a run were (saved in `RUN_INFO`)."""
    return {
        "optimizer": {"name": "adamw", **asdict(optimizer_preset(policy_config)), "impl": config.adamw_impl},
        "lr_schedule": {
            "name": "linear warm-up, cosine decay to 5 % of the peak, times the stage's lr_scale",
            "warmup_steps": config.warmup_steps,
            "steps": config.steps,
            "floor": LR_FLOOR,
            "stage_lr_scales": {s.name: s.lr_scale for s in stages},
        },
    }


def set_adamw_impl(optimizer: torch.optim.AdamW, impl: str) -> None:
    """Switch `optimizer` to kernel path `impl` (a loaded state dict brings its own)."""
    for group in optimizer.param_groups:
        group.update(_ADAMW_FLAGS[impl])


def _save_checkpoint(out: Path, step: int, policy, pre, post, optimizer, scheduler, ema: WeightAverage | None, curve: list[dict]) -> None:
    from lerobot.utils.train_utils import save_training_state

    final = out / CHECKPOINTS / f"step_{step:07d}"
    tmp = out / CHECKPOINTS / f".step_{step:07d}.partial"
    shutil.rmtree(tmp, ignore_errors=True)
    policy.save_pretrained(tmp / "pretrained_model")
    pre.save_pretrained(tmp / "pretrained_model")
    post.save_pretrained(tmp / "pretrained_model")
    if ema is not None:
        from safetensors.torch import save_file

        save_file(ema.state(), str(tmp / "ema.safetensors"))
    save_training_state(tmp, step, optimizer, scheduler)
    atomic_write_json(tmp / "curve.json", curve)
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)
    atomic_write_json(out / CHECKPOINTS / LAST, {"step": step, "dir": final.name})
    for older in (out / CHECKPOINTS).glob("step_*"):  # resuming needs the newest only (E-054: ten kept were 1.3 GB a BC-ResNet run)
        if older != final:
            shutil.rmtree(older)


def _resume(out: Path, policy, optimizer, scheduler, ema: WeightAverage | None) -> tuple[int, list[dict]]:
    from lerobot.utils.train_utils import load_training_state
    from safetensors.torch import load_file

    pointer = out / CHECKPOINTS / LAST
    if not pointer.exists():
        return 0, []
    last = out / CHECKPOINTS / json.loads(pointer.read_text())["dir"]
    state = load_file(str(last / "pretrained_model" / "model.safetensors"))
    policy.load_state_dict(state, strict=True)
    step, _, _ = load_training_state(last, optimizer, scheduler)
    if ema is not None:
        ema.load_state(load_file(str(last / "ema.safetensors")))
    return step, json.loads((last / "curve.json").read_text())


def _restore_kept_checkpoint(out: Path, store: Path) -> None:
    """Put the checkpoint kept in `store` into `out` when `out` has none of its own (a folder
    without `LAST` holds only an interrupted write, replaced)."""
    if (out / CHECKPOINTS / LAST).exists():
        return
    shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)
    if restore_copy(store, out / CHECKPOINTS):
        step = json.loads((out / CHECKPOINTS / LAST).read_text())["step"]
        print(f"train: resuming at step {step} from the checkpoint kept in {store}", file=sys.stderr)


def _perception_samples(policy, perception: Path | str | None, config: TrainConfig) -> PerceptionSamples | None:
    """The perception set's batches when `perception_batch` > 0 and the policy has a read-out to train."""
    if config.perception_batch == 0:
        return None
    if not policy.aux_heads():
        print(f"train: {config.policy} has no auxiliary read-out; train.perception_batch is ignored", file=sys.stderr)
        return None
    if perception is None:
        raise ValueError(
            f"train.perception_batch is {config.perception_batch}: pass the perception set (--perception DIR, "
            "written by `copolicy perception`)"
        )
    return PerceptionSamples(perception, policy.image_key)


@dataclass
class TrainingRun:
    """Everything one training run works with, built once (`build_run`) and used by the loop and the save."""

    policy: Any
    pre: Any  # LeRobot preprocessor pipeline
    post: Any  # LeRobot postprocessor pipeline
    policy_config: Any
    mode: str
    stages: tuple[TrainingStage, ...]
    channels_last: bool
    train_samples: dict[str, SegmentSamples]  # per training mode
    val_samples: SegmentSamples | None
    perception_samples: PerceptionSamples | None
    optimizer: torch.optim.AdamW
    scheduler: torch.optim.lr_scheduler.LambdaLR
    clip_norm: float
    ema: WeightAverage | None
    ema_schedule: Any


def build_run(dataset: Path, perception: Path | str | None, config: TrainConfig) -> TrainingRun:
    """The policy, its data (train samples per mode, val samples, perception set), AdamW, the schedule and the EMA."""
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    policy, pre, post, policy_config = build_policy(config, LeRobotDatasetMetadata("copolicy/chime", root=Path(dataset)))
    stages = policy_config.training_stages(config.steps)
    obs_indices = policy_config.observation_delta_indices
    key = policy_config.action_key
    aux = policy_config.privileged_pose or any(
        w > 0 for w in (policy_config.aux_pose_weight, policy_config.aux_camera_weight, policy_config.aux_target_weight)
    )
    train_samples = {
        m: SegmentSamples(
            dataset, "train", policy_config.horizon, m, obs_indices, action_key=key, aux_pose=aux, percent=config.train_percent
        )
        for m in dict.fromkeys(s.mode for s in stages)
    }
    try:  # the val loss is the policy's loss alone (no auxiliary term) unless the pose is its input
        val_samples = SegmentSamples(
            dataset, "val", policy_config.horizon, stages[-1].mode, obs_indices, action_key=key, aux_pose=policy_config.privileged_pose
        )
    except EmptySplitError as exc:  # tiny datasets (e.g. the smoke profile) may have no val scene
        print(f"train: {exc}; training without validation loss", file=sys.stderr)
        val_samples = None
    perception_samples = _perception_samples(policy, perception, config)
    optimizer = make_optimizer(policy, policy_config, config.adamw_impl)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, _lr_lambda(config.warmup_steps, config.steps, stages))
    schedule = ema_schedule(config.ema_decay, policy_config)
    return TrainingRun(
        policy,
        pre,
        post,
        policy_config,
        policy_config.mode,
        stages,
        policy_spec(config.policy).channels_last,
        train_samples,
        val_samples,
        perception_samples,
        optimizer,
        scheduler,
        optimizer_preset(policy_config).grad_clip_norm,
        WeightAverage(policy.parameters(), schedule) if schedule.enabled else None,
        schedule,
    )


def train_step(run: TrainingRun, config: TrainConfig, step: int, stage: TrainingStage) -> float:
    """One optimiser step at `step` on `stage`'s samples (+ the perception batch): the loss, clipped
    gradients, AdamW, the schedule and the EMA. Returns the step's training loss."""
    samples = run.train_samples[stage.mode]
    batch = augment(preprocess(run.pre, samples.batch(_batch_positions(len(samples), config.batch_size, config.seed, step))), config, step)
    perception = perception_batch(run.perception_samples, config, step)
    loss = step_loss(run.policy, memory_layout(batch, run.channels_last), memory_layout(perception, run.channels_last), config)
    run.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(run.policy.parameters(), run.clip_norm)
    run.optimizer.step()
    run.scheduler.step()
    if run.ema is not None:
        run.ema.update(step + 1)
    return loss.item()


def train_loop(
    run: TrainingRun, out: Path, config: TrainConfig, step: int, curve: list[dict], progress: bool, resume_store: Path | None = None
) -> int:
    """Steps from `step` (0, or a resumed checkpoint's) to `config.steps`, appending a curve row
    each step (val loss every `val_every`), a checkpoint every `checkpoint_every` and at the end;
    each checkpoint is also kept in `resume_store` when given (`infra.resume_store`). Returns the
    samples trained on."""
    bar = tqdm(total=config.steps, initial=step, desc=f"train {config.policy} seed {config.seed}", unit="step", disable=not progress)
    run.policy.train()
    stage, samples_seen = None, 0
    while step < config.steps:
        if stage != stage_at(run.stages, step):
            stage = stage_at(run.stages, step)
            _apply_freezing(run.policy, stage)
            bar.set_description(f"train {config.policy} seed {config.seed} [{stage.name}: {stage.mode}]")
        row = {"step": step + 1, "train_loss": train_step(run, config, step, stage), "lr": run.scheduler.get_last_lr()[0]}
        step += 1
        samples_seen += config.batch_size
        if run.val_samples is not None and (step % config.val_every == 0 or step == config.steps):
            row["val_loss"] = validation_loss(run.policy, run.pre, run.val_samples, config)
        curve.append(row)
        bar.set_postfix(loss=f"{row['train_loss']:.3f}")
        bar.update()
        if step % config.checkpoint_every == 0 or step == config.steps:
            with standard_layout(run.policy, run.optimizer, run.channels_last):
                _save_checkpoint(out, step, run.policy, run.pre, run.post, run.optimizer, run.scheduler, run.ema, curve)
            if resume_store is not None:
                keep_copy(out / CHECKPOINTS, resume_store, f"step_{step:07d}")
    bar.close()
    return samples_seen


def save_model(run: TrainingRun, out: Path, config: TrainConfig) -> None:
    """`out/model/`: the final weights (the EMA's where enabled), the processors and `RUN_INFO`."""
    if run.ema is not None:
        run.ema.copy_to_parameters()
    if run.channels_last:
        _set_layout(run.policy, run.optimizer, torch.contiguous_format)
    model_dir = out / "model"
    shutil.rmtree(model_dir, ignore_errors=True)
    run.policy.save_pretrained(model_dir)
    run.pre.save_pretrained(model_dir)
    run.post.save_pretrained(model_dir)
    atomic_write_json(
        model_dir / RUN_INFO,
        {
            "policy": config.policy,
            "mode": run.mode,
            "seed": config.seed,
            "steps": config.steps,
            "overrides": dict(config.overrides),
            "stages": [asdict(s) for s in run.stages],
            **schedule_record(config, run.policy_config, run.stages),
        },
    )


def run_metrics(run: TrainingRun, config: TrainConfig, curve: list[dict]) -> dict:
    """`metrics.json`: losses, data sizes, threads, precision, EMA — the same bytes for the same
    params, seed and machine class, since the stages downstream read this folder (timings are in
    `run_timing`, which they do not)."""
    vals = [r["val_loss"] for r in curve if "val_loss" in r]
    schedule = run.ema_schedule
    return {
        "policy": config.policy,
        "seed": config.seed,
        "steps": config.steps,
        "batch_size": config.batch_size,
        "mode": run.mode,
        "stages": [s.name for s in run.stages],
        "final_train_loss": curve[-1]["train_loss"],
        "final_val_loss": vals[-1] if vals else None,
        "best_val_loss": min(vals) if vals else None,
        "parameters": sum(p.numel() for p in run.policy.parameters()),
        "train_samples": {m: len(v) for m, v in run.train_samples.items()},
        "perception_scenes": len(run.perception_samples) if run.perception_samples is not None else 0,
        "val_samples": len(run.val_samples) if run.val_samples is not None else 0,
        "threads": config.threads,
        "device": config.device,
        "channels_last": run.channels_last,
        "precision": resolved_precision(config),
        "precision_requested": config.precision,
        "ema": {"decay": schedule.decay, "power": schedule.power, "inv_gamma": schedule.inv_gamma, "max_decay": schedule.max_decay}
        if run.ema is not None
        else None,
    }


def run_timing(config: TrainConfig, seconds: float, samples_seen: int) -> dict:
    """This process's training time: `wall_s` (s, from the first step it ran to the last, model
    save excluded) and `samples_per_s` over those steps (None when it ran none: a finished run
    resumed)."""
    return {
        "policy": config.policy,
        "seed": config.seed,
        "threads": config.threads,
        "precision": resolved_precision(config),
        "wall_s": seconds,
        "samples_per_s": samples_seen / seconds if seconds > 0 and samples_seen else None,
    }


def _write_curve(out: Path, curve: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=["step", "train_loss", "val_loss", "lr"])
    writer.writeheader()
    writer.writerows(curve)
    with atomic_open(out / "curve.csv", "w") as handle:
        handle.write(buffer.getvalue())


def train(
    dataset: Path | str,
    out: Path | str,
    config: TrainConfig,
    progress: bool = True,
    perception: Path | str | None = None,
    force: bool = False,
    resume_store: Path | None = None,
) -> dict:
    """Train and write `out/model/` (final weights, EMA if enabled), `metrics.json`, `curve.csv`;
    resumes from `out`'s newest checkpoint, or, when `out` has none, from the one kept in
    `resume_store` (a folder outside the work tree that outlives DVC's removal of `out`;
    `infra.resume_store`). `perception`: a perception set directory, used when
    `config.perception_batch` > 0. Returns the metrics with this process's `run_timing` under
    `timing` (not written into `out`: `copolicy train --timing FILE` keeps it beside the run)."""
    torch.set_num_threads(config.threads)
    random.seed(config.seed)  # the Python and NumPy generators a checkpoint records (rng_state.safetensors): seeded, so
    np.random.seed(config.seed)  # two runs of one seed write the same bytes (E-057); torch is seeded where the policy is built
    out = own_output(out, "train", inputs=[dataset, perception], force=force)  # resumes its own run; never writes into another folder
    run = build_run(Path(dataset), perception, config)
    if resume_store is not None:
        _restore_kept_checkpoint(out, resume_store)
    step, curve = _resume(out, run.policy, run.optimizer, run.scheduler, run.ema)
    set_adamw_impl(run.optimizer, config.adamw_impl)  # a resumed optimizer state carries the path it was saved with
    if run.channels_last:
        _set_layout(run.policy, run.optimizer, torch.channels_last)
    start = time.perf_counter()
    samples_seen = train_loop(run, out, config, step, curve, progress, resume_store)
    seconds = time.perf_counter() - start
    save_model(run, out, config)
    metrics = run_metrics(run, config, curve)
    atomic_write_json(out / "metrics.json", metrics)
    _write_curve(out, curve)
    return {**metrics, "timing": run_timing(config, seconds, samples_seen)}
