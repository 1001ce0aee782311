"""Config members every copolicy segment policy shares (used beside LeRobot's PreTrainedConfig):
one observation step, an action segment of `horizon` steps, the optimizer the trainer runs, and the
training-stage schedule (one stage unless a recipe says otherwise).
The dataclass supplies horizon, mode, optimizer_lr, optimizer_weight_decay."""

from __future__ import annotations

from dataclasses import dataclass

from lerobot.optim.optimizers import AdamWConfig


@dataclass(frozen=True)
class TrainingStage:
    """Steps [start_step, next stage's start) train on `mode` samples at `lr_scale` x the schedule,
    with parameters whose names start with one of `frozen` held fixed."""

    name: str
    start_step: int
    mode: str
    lr_scale: float = 1.0
    frozen: tuple[str, ...] = ()


ACTION_SPACES = ("joints", "strike")
MODES = ("keyframe", "chunk", "refine")
STRIKE_MODES = ("keyframe", "refine")
REFINE_LEAD_S = 0.3  # refine: training frames and re-calls up to this long (s) before the planned contact


def check_mode(policy: str, mode: str) -> None:
    if mode not in MODES:
        raise ValueError(f"{policy}.mode: expected one of {MODES}, got {mode!r}")


class TrainerPresetsMixin:
    """The optimizer and schedule presets of every copolicy policy config, as `training.trainer` runs them.

    The trainer builds AdamW from `get_optimizer_preset()` (lr, betas, eps, weight decay, gradient
    clipping; the config supplies `optimizer_lr` and `optimizer_weight_decay`). The learning-rate
    schedule is the training recipe's, the same for every method (`train.warmup_steps` of linear
    warm-up, cosine decay to 5 % of the peak at `train.steps`, times each training stage's
    `lr_scale`), recorded in every saved model's `copolicy_policy.json`; a config carries none, so
    it claims no schedule that did not run. List this mixin before a LeRobot config class so that
    its presets win."""

    def get_optimizer_preset(self) -> AdamWConfig:
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay)

    def get_scheduler_preset(self) -> None:
        return None


class SegmentConfigMixin(TrainerPresetsMixin):
    """`action_space` "joints": the segment tau (horizon, 12) rad; "strike": the task-space strike
    (1, 8) (`pipeline.teleop.strike.StrikeTarget`), rendered to joints by the robot's own IK at
    execution, so it needs horizon = n_action_steps = 1, and mode "keyframe" (one call on the
    pre-action frame) or "refine" (trained on every frame until `REFINE_LEAD_S` before contact,
    all labelled with the episode's strike; executed by re-calling on each new frame of the
    approach and re-rendering the rest of the strike)."""

    def validate_action_space(self, policy: str) -> None:
        if self.action_space not in ACTION_SPACES:
            raise ValueError(f"{policy}.action_space: expected one of {ACTION_SPACES}, got {self.action_space!r}")
        if self.action_space == "joints" and self.mode == "refine":
            raise ValueError(f"{policy}.mode 'refine' re-renders a strike: it needs action_space 'strike'")
        if self.action_space == "strike" and (self.horizon != 1 or self.n_action_steps != 1 or self.mode not in STRIKE_MODES):
            raise ValueError(
                f"{policy}.action_space 'strike' needs horizon = n_action_steps = 1 and mode in {STRIKE_MODES}, "
                f"got horizon={self.horizon}, n_action_steps={self.n_action_steps}, mode={self.mode!r}"
            )

    @property
    def action_key(self) -> str:
        """The dataset feature this policy learns (the trainer feeds it to the policy as `action`)."""
        from pipeline.dataset.layout import ACTION_KEY, STRIKE_KEY

        return STRIKE_KEY if self.action_space == "strike" else ACTION_KEY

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
