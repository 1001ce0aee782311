"""`train` params: what one training run does (no torch import, so reading params stays fast)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

PRECISIONS = ("auto", "fp32", "bf16")
ADAMW_IMPLS = ("loop", "foreach", "fused")  # torch's kernel paths for one AdamW update (training.trainer.make_optimizer)


@dataclass(frozen=True)
class TrainConfig:
    """params `train`: the policy, its step budget, batch, seed, the schedule, the perception batch, threads,
    precision, AdamW path, EMA and the registry overrides; checked on construction."""

    policy: str = "gmp"
    steps: int = 300
    batch_size: int = 16
    seed: int = 0
    device: str = "cpu"
    threads: int = 2
    warmup_steps: int = 30
    ema_decay: float = 0.0  # 0 = off
    val_every: int = 100
    checkpoint_every: int = 100
    val_batches: int = 4
    image_shift_px: int = 0  # > 0: random-shift augmentation of training frames by up to this many pixels (training.augment)
    # (low, high): each training frame's colours times a gain uniform in it (training.augment); (1, 1) = off
    image_brightness: tuple[float, float] = (1.0, 1.0)
    perception_batch: int = 0  # > 0: frames per step from the perception set for the auxiliary losses (policies with read-outs)
    precision: str = "fp32"  # "bf16": the forward passes under bf16 autocast, fp32 weights, heads and losses (training.trainer.autocast); "auto": bf16 where the device has native bf16 (training.trainer.resolved_precision)
    adamw_impl: str = "foreach"  # "loop" (torch's CPU default: a few ops per weight tensor), "foreach" (one op per step for all tensors) or "fused"; the same update (E-051)
    train_percent: int = 100  # share of the train split's demonstrations used (its first episodes by index): the data-scaling curve
    ray_address: str | None = None  # e.g. auto or ray://head:10001: `copolicy train` runs as a Ray task there (training.ray_train)
    overrides: dict[str, Any] = field(default_factory=dict)  # policy config fields, e.g. {"mode": "chunk"}

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "val_every", "checkpoint_every", "threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"train.{name} must be >= 1, got {getattr(self, name)}")
        if self.perception_batch < 0:
            raise ValueError(f"train.perception_batch must be >= 0, got {self.perception_batch}")
        if not 1 <= self.train_percent <= 100:
            raise ValueError(f"train.train_percent must be in [1, 100], got {self.train_percent}")
        if self.precision not in PRECISIONS:
            raise ValueError(f"train.precision must be one of {PRECISIONS}, got {self.precision!r}")
        if self.adamw_impl not in ADAMW_IMPLS:
            raise ValueError(f"train.adamw_impl must be one of {ADAMW_IMPLS}, got {self.adamw_impl!r}")
        if self.image_shift_px < 0:
            raise ValueError(f"train.image_shift_px must be >= 0, got {self.image_shift_px}")
        if len(self.image_brightness) != 2 or not 0.0 < self.image_brightness[0] <= self.image_brightness[1]:
            raise ValueError(f"train.image_brightness must be [low, high] with 0 < low <= high, got {list(self.image_brightness)}")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ValueError(f"train.ema_decay must be in [0, 1), got {self.ema_decay}")
