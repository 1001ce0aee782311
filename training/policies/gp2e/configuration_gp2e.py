"""GP2E configuration (LeRobot `PreTrainedConfig` subclass registered as "gp2e")."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import NormalizationMode

from training.policies.segment_config import MODES, SegmentConfigMixin, TrainingStage


@PreTrainedConfig.register_subclass("gp2e")
@dataclass
class GP2EConfig(SegmentConfigMixin, PreTrainedConfig):
    """Frame + env state + state -> segment (horizon, action_dim): joint self-attention over image
    patch tokens and conditioning tokens, MSE; two training stages (see the package docstring)."""

    n_obs_steps: int = 1
    horizon: int = 32
    n_action_steps: int = 32
    mode: str = "keyframe"  # the fine-tuning (final) stage's samples, and how it is executed
    action_space: str = "joints"  # or "strike" (see SegmentConfigMixin)
    aux_pose_weight: float = 0.0  # > 0: training-only loss on the recorded rack pose read out from the stem's patch-token grid
    aux_camera_weight: float = 0.0  # > 0: the same for the recorded camera jitter
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.MEAN_STD,
            "ENV": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.MEAN_STD,
        }
    )
    image_size: int = 128
    stem_channels: tuple[int, ...] = (32, 64)  # stride-2 conv stages before the 2x2 patch embedding
    token_dim: int = 128
    token_layers: int = 4
    token_heads: int = 4
    fusion_dim: int = 256
    # the two-stage strategy
    pretrain_fraction: float = 0.5
    pretrain_mode: str = "chunk"
    finetune_lr_scale: float = 0.3
    finetune_freeze_stem: bool = True
    optimizer_lr: float = 3e-4
    optimizer_weight_decay: float = 1e-4

    def __post_init__(self) -> None:
        super().__post_init__()
        self.validate_action_space("gp2e")
        for name in ("mode", "pretrain_mode"):
            if getattr(self, name) not in MODES:
                raise ValueError(f"gp2e.{name}: expected one of {MODES}, got {getattr(self, name)!r}")
        if not 0.0 <= self.pretrain_fraction < 1.0:
            raise ValueError(f"gp2e.pretrain_fraction must be in [0, 1), got {self.pretrain_fraction}")
        if not 0.0 < self.finetune_lr_scale <= 1.0:
            raise ValueError(f"gp2e.finetune_lr_scale must be in (0, 1], got {self.finetune_lr_scale}")
        if self.image_size % (2 ** (len(self.stem_channels) + 1)):
            raise ValueError(
                f"gp2e.image_size ({self.image_size}) must be a multiple of {2 ** (len(self.stem_channels) + 1)} for {len(self.stem_channels)} stem stages"
            )
        if self.token_dim % self.token_heads:
            raise ValueError(f"gp2e.token_dim ({self.token_dim}) must be a multiple of token_heads ({self.token_heads})")
        if not 1 <= self.n_action_steps <= self.horizon:
            raise ValueError(f"gp2e.n_action_steps must be in [1, horizon={self.horizon}], got {self.n_action_steps}")

    def training_stages(self, total_steps: int) -> tuple[TrainingStage, ...]:
        """Pre-training on `pretrain_mode` samples, then fine-tuning (always >= 1 step) on `mode` samples."""
        pretrain = min(int(round(self.pretrain_fraction * total_steps)), total_steps - 1)
        finetune = TrainingStage(
            "finetune", max(pretrain, 0), self.mode, self.finetune_lr_scale, ("stem.",) if self.finetune_freeze_stem else ()
        )
        return (TrainingStage("pretrain", 0, self.pretrain_mode), finetune) if pretrain > 0 else (finetune,)

    def validate_features(self) -> None:
        if len(self.image_features) != 1:
            raise ValueError(f"gp2e needs exactly one image input, got {list(self.image_features)}")
        if self.env_state_feature is None or self.action_feature is None:
            raise ValueError("gp2e needs observation.environment_state and action")
