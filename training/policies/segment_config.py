"""Config members every copolicy segment policy shares (used beside LeRobot's PreTrainedConfig):
one observation step, an action segment of `horizon` steps, AdamW and warm-up + cosine presets.
The dataclass supplies horizon, optimizer_lr, optimizer_weight_decay, warmup_steps, decay_steps."""

from __future__ import annotations

from lerobot.optim.optimizers import AdamWConfig
from lerobot.optim.schedulers import CosineDecayWithWarmupSchedulerConfig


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

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay)

    def get_scheduler_preset(self) -> CosineDecayWithWarmupSchedulerConfig:
        return CosineDecayWithWarmupSchedulerConfig(num_warmup_steps=self.warmup_steps, num_decay_steps=self.decay_steps, peak_lr=self.optimizer_lr, decay_lr=self.optimizer_lr * 0.05)
