"""Config members every copolicy segment policy shares (used beside LeRobot's PreTrainedConfig):
one observation step and an action segment of `horizon` steps in the joint or the strike action
space, on top of the policy contract (`training.policies.contract`).
`SegmentPolicyConfig` declares the fields and checks GMP, BC and GP2E share; the LeRobot-based
configs (Diffusion Policy, ACT) take `PolicyConfigContract` and the action-space constants."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import NormalizationMode

from training.policies.contract import PolicyConfigContract

ACTION_SPACES = ("joints", "strike")
MODES = ("keyframe", "chunk", "refine")
STRIKE_MODES = ("keyframe", "refine")
REFINE_LEAD_S = 0.3  # refine: training frames and re-calls up to this long (s) before the planned contact


def check_mode(policy: str, mode: str) -> None:
    """Raise ValueError naming `policy` unless `mode` is one of MODES."""
    if mode not in MODES:
        raise ValueError(f"{policy}.mode: expected one of {MODES}, got {mode!r}")


class SegmentConfigMixin(PolicyConfigContract):
    """`action_space` "joints": the segment tau (horizon, 12) rad; "strike": the task-space strike
    (1, 8) (`pipeline.teleop.strike.StrikeTarget`), rendered to joints by the robot's own IK at
    execution, so it needs horizon = n_action_steps = 1, and mode "keyframe" (one call on the
    pre-action frame) or "refine" (trained on every frame until `REFINE_LEAD_S` before contact,
    all labelled with the episode's strike; executed by re-calling on each new frame of the
    approach and re-rendering the rest of the strike)."""

    def validate_action_space(self, policy: str) -> None:
        """Raise ValueError naming `policy` for an unknown action space or a mode/horizon it cannot run."""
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
        """None: one observation step."""
        return None

    @property
    def action_delta_indices(self) -> list[int]:
        """The `horizon` action steps a sample's target spans, from its frame on."""
        return list(range(self.horizon))

    @property
    def reward_delta_indices(self) -> None:
        """None: no rewards."""
        return None


def _segment_normalization() -> dict[str, NormalizationMode]:
    """Frames in [0, 1] as they are; state, note plan + c and the action standardised."""
    return {
        "VISUAL": NormalizationMode.IDENTITY,
        "STATE": NormalizationMode.MEAN_STD,
        "ENV": NormalizationMode.MEAN_STD,
        "ACTION": NormalizationMode.MEAN_STD,
    }


@dataclass
class SegmentPolicyConfig(SegmentConfigMixin, PreTrainedConfig):
    """The fields and checks every copolicy one-frame segment policy (GMP, BC, GP2E) shares.

    One frame (`image_size` x `image_size` px once resized) + joint state + note plan and c in; a
    segment of `horizon` steps out, `n_action_steps` of them executed per call; `mode` and
    `action_space` as `SegmentConfigMixin` says; `aux_*_weight` > 0 adds a training-only read-out
    loss (`training.policies.read_outs`). A subclass sets `policy_name`, which prefixes its errors."""

    policy_name: ClassVar[str] = "segment"

    n_obs_steps: int = 1
    horizon: int = 32  # H, control steps
    n_action_steps: int = 32  # actions executed per policy call
    mode: str = "keyframe"
    action_space: str = "joints"  # or "strike" (see SegmentConfigMixin)
    aux_pose_weight: float = 0.0  # > 0: training-only loss on the recorded rack pose read out from the image feature
    aux_camera_weight: float = 0.0  # > 0: training-only loss on the recorded camera jitter read out from the image feature
    aux_target_weight: float = 0.0  # > 0: training-only loss on where the planned note's tube hangs, read per tube slot
    normalization_mapping: dict[str, NormalizationMode] = field(default_factory=_segment_normalization)
    image_size: int = 128  # px; frames are resized to image_size x image_size
    optimizer_lr: float = 3e-4
    optimizer_weight_decay: float = 1e-4

    def __post_init__(self) -> None:
        super().__post_init__()
        check_mode(self.policy_name, self.mode)
        self.validate_action_space(self.policy_name)
        if not 1 <= self.n_action_steps <= self.horizon:
            raise ValueError(f"{self.policy_name}.n_action_steps must be in [1, horizon={self.horizon}], got {self.n_action_steps}")

    def validate_features(self) -> None:
        """Raise ValueError unless the features are one image, the environment state and an action."""
        if len(self.image_features) != 1:
            raise ValueError(f"{self.policy_name} needs exactly one image input, got {list(self.image_features)}")
        if self.env_state_feature is None:
            raise ValueError(f"{self.policy_name} needs observation.environment_state (note plan + constraints)")
        if self.action_feature is None:
            raise ValueError(f"{self.policy_name} needs an action output feature")
