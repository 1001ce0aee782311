"""Config members every copolicy segment policy shares (used beside LeRobot's PreTrainedConfig):
one observation step, an action segment of `horizon` steps, AdamW and warm-up + cosine presets,
and the training-stage schedule (one stage unless a recipe says otherwise).
The dataclass supplies horizon, mode, optimizer_lr, optimizer_weight_decay, warmup_steps, decay_steps."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.optim.optimizers import AdamWConfig
from lerobot.optim.schedulers import CosineDecayWithWarmupSchedulerConfig


@dataclass(frozen=True)
class TrainingStage:
    """Steps [start_step, next stage's start) train on `mode` samples at `lr_scale` x the schedule,
    with parameters whose names start with one of `frozen` held fixed."""

    name: str
    start_step: int
    mode: str
    lr_scale: float = 1.0
    frozen: tuple[str, ...] = ()


class SegmentConfigMixin:
    @property
    def observation_delta_indices(self) -> None:
        return None

    @property
    def action_delta_indices(self) -> list[int]:
        return list(range(self.horizon))

    @property
    def reward_delta_indices(self) -> None:
        return None

    def training_stages(self, total_steps: int) -> tuple[TrainingStage, ...]:
        return (TrainingStage("train", 0, self.mode),)

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay)

    def get_scheduler_preset(self) -> CosineDecayWithWarmupSchedulerConfig:
        return CosineDecayWithWarmupSchedulerConfig(num_warmup_steps=self.warmup_steps, num_decay_steps=self.decay_steps, peak_lr=self.optimizer_lr, decay_lr=self.optimizer_lr * 0.05)
