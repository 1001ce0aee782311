"""BC baseline configuration (LeRobot `PreTrainedConfig` subclass registered as "bc")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig

from training.policies.segment_config import SegmentPolicyConfig

ENCODERS = ("resnet", "tokens")


@PreTrainedConfig.register_subclass("bc")
@dataclass
class BCConfig(SegmentPolicyConfig):
    """Frame + env state + state -> segment (horizon, action_dim) by MSE regression."""

    policy_name: ClassVar[str] = "bc"
    encoder: str = "resnet"
    # tokens encoder
    patch_size: int = 16
    token_dim: int = 128
    token_layers: int = 4
    token_heads: int = 4
    cond_dim: int = 128
    fusion_dim: int = 256

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.encoder not in ENCODERS:
            raise ValueError(f"bc.encoder: expected one of {ENCODERS}, got {self.encoder!r}")
        if self.image_size % self.patch_size:
            raise ValueError(f"bc.image_size ({self.image_size}) must be a multiple of patch_size ({self.patch_size})")
