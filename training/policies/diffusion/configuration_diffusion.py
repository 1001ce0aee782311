"""Diffusion Policy configuration: LeRobot's `DiffusionConfig` plus the action space, the
training-only read-outs and the EMA recipe (registered as "copolicy_diffusion")."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import NormalizationMode
from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig

from training.policies.contract import PolicyConfigContract
from training.policies.segment_config import ACTION_SPACES, check_mode


@PreTrainedConfig.register_subclass("copolicy_diffusion")
@dataclass
class CopolicyDiffusionConfig(PolicyConfigContract, DiffusionConfig):
    """`action_space` "strike": the task-space strike (8,) that every copolicy policy predicts,
    tiled over the U-Net's `horizon` (LeRobot requires horizon % 2**len(down_dims) == 0) and read
    back as the mean over that axis; "joints": LeRobot's own dense segment (horizon, 12).

    Images reach the model in [0, 1] (VISUAL identity) and are mapped to [-1, 1] inside it, as
    Chi et al.'s image range normaliser does, so that perception-set frames, which bypass the
    processors, are treated the same. `ema_power` > 0 asks the trainer for Diffusion Policy's
    EMA of the weights (training.ema)."""

    action_space: str = "strike"
    mode: str = "keyframe"  # the frames it trains on and how it is called (training.policies.segment_config.MODES)
    aux_pose_weight: float = 0.0  # > 0: training-only loss on the recorded rack pose read out from the image feature
    aux_camera_weight: float = 0.0  # > 0: the same for the recorded camera jitter
    aux_target_weight: float = 0.0  # > 0: the same for where the planned note's tube hangs (read per tube slot)
    ema_power: float = 0.75  # Chi et al.'s EMAModel: power 0.75, inv_gamma 1, max decay 0.9999
    ema_inv_gamma: float = 1.0
    ema_max_decay: float = 0.9999
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.MIN_MAX,
            "ENV": NormalizationMode.MIN_MAX,
            "ACTION": NormalizationMode.MIN_MAX,
        }
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        check_mode("copolicy_diffusion", self.mode)
        if self.action_space not in ACTION_SPACES:
            raise ValueError(f"copolicy_diffusion.action_space: expected one of {ACTION_SPACES}, got {self.action_space!r}")
        if self.action_space == "joints" and self.mode == "refine":
            raise ValueError("copolicy_diffusion.mode 'refine' re-renders a strike: it needs action_space 'strike'")
        if self.action_space == "strike" and (self.n_obs_steps != 1 or self.n_action_steps != self.horizon):
            raise ValueError(
                "copolicy_diffusion over the strike: needs n_obs_steps = 1 and n_action_steps = horizon (the tiled axis), "
                f"got n_obs_steps={self.n_obs_steps}, n_action_steps={self.n_action_steps}, horizon={self.horizon}"
            )

    @property
    def action_key(self) -> str:
        """The dataset feature this policy learns (the trainer feeds it to the policy as `action`)."""
        from pipeline.dataset.layout import ACTION_KEY, STRIKE_KEY

        return STRIKE_KEY if self.action_space == "strike" else ACTION_KEY
