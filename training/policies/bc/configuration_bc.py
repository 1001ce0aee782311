"""BC baseline configuration (LeRobot `PreTrainedConfig` subclass registered as "bc")."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import NormalizationMode

from training.policies.segment_config import SegmentConfigMixin, check_mode

ENCODERS = ("resnet", "tokens")


@PreTrainedConfig.register_subclass("bc")
@dataclass
class BCConfig(SegmentConfigMixin, PreTrainedConfig):
    """Frame + env state + state -> segment (horizon, action_dim) by MSE regression."""

    n_obs_steps: int = 1
    horizon: int = 32
    n_action_steps: int = 32
    mode: str = "keyframe"
    action_space: str = "joints"  # or "strike" (see SegmentConfigMixin)
    aux_pose_weight: float = 0.0  # > 0: training-only loss on the recorded rack pose read out from the image feature
    aux_camera_weight: float = 0.0  # > 0: training-only loss on the recorded camera jitter read out from the image feature
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.MEAN_STD,
            "ENV": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.MEAN_STD,
        }
    )
    encoder: str = "resnet"
    image_size: int = 128
    # tokens encoder
    patch_size: int = 16
    token_dim: int = 128
    token_layers: int = 4
    token_heads: int = 4
    cond_dim: int = 128
    fusion_dim: int = 256
    optimizer_lr: float = 3e-4
    optimizer_weight_decay: float = 1e-4

    def __post_init__(self) -> None:
        super().__post_init__()
        check_mode("bc", self.mode)
        self.validate_action_space("bc")
        if self.encoder not in ENCODERS:
            raise ValueError(f"bc.encoder: expected one of {ENCODERS}, got {self.encoder!r}")
        if self.image_size % self.patch_size:
            raise ValueError(f"bc.image_size ({self.image_size}) must be a multiple of patch_size ({self.patch_size})")
        if not 1 <= self.n_action_steps <= self.horizon:
            raise ValueError(f"bc.n_action_steps must be in [1, horizon={self.horizon}], got {self.n_action_steps}")

    def validate_features(self) -> None:
        if len(self.image_features) != 1:
            raise ValueError(f"bc needs exactly one image input, got {list(self.image_features)}")
        if self.env_state_feature is None or self.action_feature is None:
            raise ValueError("bc needs observation.environment_state and action")
