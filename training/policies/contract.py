"""What the trainer, the controllers, the EMA and the exporter may ask of a copolicy policy.

Every policy of `training.registry` is a LeRobot `PreTrainedPolicy` whose config is a LeRobot
`PreTrainedConfig`; on top of LeRobot's interface they promise the members below, so no caller
probes for them (`getattr` with a default, `hasattr`). A new policy takes `PolicyConfigContract`
among its config's bases and `training.policies.read_outs.ReadOutMixin` among its policy's, and
`check_policy` (run by the trainer and the checkpoint loader) says what it lacks.

Config (`PolicyConfigContract` and the config's own fields):
- `action_space` ("joints" | "strike") and `action_key` (the dataset feature it learns);
- `mode` ("keyframe" | "chunk" | "refine": which frames it trains on and how it is executed);
- `horizon` and `n_action_steps` (steps of the learned target, steps executed per call);
- `aux_pose_weight`, `aux_camera_weight`, `aux_target_weight` (> 0: training-only read-outs of the image feature);
- `privileged_pose` (the ladder's reference reads the recorded rack pose: not a policy);
- `ema_power`, `ema_inv_gamma`, `ema_max_decay` (the policy's own EMA schedule; power 0: the
  run's `train.ema_decay`);
- `training_stages(total_steps)` (one stage of `mode` unless a recipe says otherwise);
- the optimizer preset (`TrainerPresetsMixin`).

Policy (`CopolicyPolicy`): `forward(batch) -> (loss, logged terms)`, `predict_action_chunk`,
`reset`, `image_key`, `image_feature(batch) -> (B, D)` and `aux_heads()`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from lerobot.optim.optimizers import AdamWConfig
from torch import Tensor


@dataclass(frozen=True)
class TrainingStage:
    """Steps [start_step, next stage's start) train on `mode` samples at `lr_scale` x the schedule,
    with parameters whose names start with one of `frozen` held fixed."""

    name: str
    start_step: int
    mode: str
    lr_scale: float = 1.0
    frozen: tuple[str, ...] = ()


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
        """AdamW at the config's learning rate and weight decay, as the trainer builds it."""
        return AdamWConfig(lr=self.optimizer_lr, weight_decay=self.optimizer_weight_decay)

    def get_scheduler_preset(self) -> None:
        """None: the schedule is the training recipe's, not the config's."""
        return None


CONFIG_MEMBERS = (
    "action_space",
    "action_key",
    "mode",
    "horizon",
    "n_action_steps",
    "aux_pose_weight",
    "aux_camera_weight",
    "aux_target_weight",
    "privileged_pose",
    "ema_power",
    "ema_inv_gamma",
    "ema_max_decay",
    "training_stages",
    "get_optimizer_preset",
)


class PolicyConfigContract(TrainerPresetsMixin):
    """The defaults of the contract's config members that most policies leave as they are; a
    config declares a dataclass field of the same name to make one a setting (GMP's
    `privileged_pose`, Diffusion Policy's EMA recipe). List it before a LeRobot config class."""

    privileged_pose = False
    ema_power = 0.0
    ema_inv_gamma = 1.0
    ema_max_decay = 0.9999

    def training_stages(self, total_steps: int) -> tuple[TrainingStage, ...]:
        """The stage schedule over `total_steps`: one stage on `mode` samples."""
        return (TrainingStage("train", 0, self.mode),)


@runtime_checkable
class CopolicyPolicy(Protocol):
    """The policy side of the contract (LeRobot's `PreTrainedPolicy` plus the read-outs)."""

    config: Any
    image_key: str

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """(loss, logged terms) on a normalised training batch."""

    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The normalised output (B, H, A) for a normalised batch."""

    def reset(self) -> None:
        """Forget per-episode state (queued actions)."""

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """The image feature h (B, D) the read-outs see."""

    def aux_heads(self) -> list:
        """The training-only read-outs: (name, head, target key, weight) each."""


def check_policy(policy: object, name: str) -> None:
    """Raise TypeError naming each contract member `policy` (registry name `name`) or its config lacks."""
    missing = [
        m for m in ("forward", "predict_action_chunk", "reset", "image_feature", "aux_heads") if not callable(getattr(policy, m, None))
    ]
    missing += [m for m in ("config", "image_key") if not hasattr(policy, m)]
    config = getattr(policy, "config", None)
    missing += [f"config.{m}" for m in CONFIG_MEMBERS if config is not None and not hasattr(config, m)]
    if missing:
        raise TypeError(
            f"policy {name!r} does not meet the copolicy policy contract (training/policies/contract.py): lacks {', '.join(missing)}"
        )
