"""GP2E configuration (LeRobot `PreTrainedConfig` subclass registered as "gp2e")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig

from training.policies.contract import TrainingStage
from training.policies.segment_config import MODES, SegmentPolicyConfig


@PreTrainedConfig.register_subclass("gp2e")
@dataclass
class GP2EConfig(SegmentPolicyConfig):
    """Frame + env state + state -> segment (horizon, action_dim): joint self-attention over image
    patch tokens and conditioning tokens, MSE; two training stages (see the package docstring).
    `mode` is the fine-tuning (final) stage's samples and how it is executed; the read-outs
    (`aux_*_weight`) read the stem's patch-token grid."""

    policy_name: ClassVar[str] = "gp2e"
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

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pretrain_mode not in MODES:
            raise ValueError(f"gp2e.pretrain_mode: expected one of {MODES}, got {self.pretrain_mode!r}")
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

    def training_stages(self, total_steps: int) -> tuple[TrainingStage, ...]:
        """Pre-training on `pretrain_mode` samples, then fine-tuning (always >= 1 step) on `mode` samples."""
        pretrain = min(int(round(self.pretrain_fraction * total_steps)), total_steps - 1)
        finetune = TrainingStage(
            "finetune", max(pretrain, 0), self.mode, self.finetune_lr_scale, ("stem.",) if self.finetune_freeze_stem else ()
        )
        return (TrainingStage("pretrain", 0, self.pretrain_mode), finetune) if pretrain > 0 else (finetune,)
