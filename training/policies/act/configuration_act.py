"""ACT configuration: LeRobot's `ACTConfig` plus the action space, the backbone normalisation and
the training-only read-outs (registered as "copolicy_act")."""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import NormalizationMode
from lerobot.policies.act.configuration_act import ACTConfig

from training.policies.contract import PolicyConfigContract
from training.policies.segment_config import STRIKE_MODES

BACKBONE_NORMS = ("group", "frozen_batch")


@PreTrainedConfig.register_subclass("copolicy_act")
@dataclass
class CopolicyACTConfig(PolicyConfigContract, ACTConfig):
    """ACT predicting the task-space strike (8,) as a chunk of one (`chunk_size` = 1).

    `backbone_norm` "group": every `FrozenBatchNorm2d` of the ResNet backbone becomes a trainable
    `GroupNorm` (channels / 16 groups, as LeRobot's Diffusion Policy does): LeRobot's frozen batch
    norm holds ImageNet statistics and is an identity on random weights, so from scratch the
    backbone would train without any normalisation. "frozen_batch" keeps LeRobot's layer.
    Images reach the model in [0, 1] (VISUAL identity) and are normalised inside it with the
    ImageNet mean and std, as the original ACT does, so perception-set frames are treated the same."""

    chunk_size: int = 1
    n_action_steps: int = 1
    mode: str = "keyframe"  # or "refine" (a strike-space policy: training.policies.segment_config.STRIKE_MODES)
    pretrained_backbone_weights: str | None = None
    backbone_norm: str = "group"
    aux_pose_weight: float = 0.0  # > 0: training-only loss on the recorded rack pose read out from the pooled backbone feature
    aux_camera_weight: float = 0.0  # > 0: the same for the recorded camera jitter
    aux_target_weight: float = 0.0  # > 0: the same for where the planned note's tube hangs (read per tube slot)
    normalization_mapping: dict[str, NormalizationMode] = field(
        default_factory=lambda: {
            "VISUAL": NormalizationMode.IDENTITY,
            "STATE": NormalizationMode.MEAN_STD,
            "ENV": NormalizationMode.MEAN_STD,
            "ACTION": NormalizationMode.MEAN_STD,
        }
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.mode not in STRIKE_MODES:
            raise ValueError(f"copolicy_act.mode: a strike-space policy trains in one of {STRIKE_MODES}, got {self.mode!r}")
        if self.backbone_norm not in BACKBONE_NORMS:
            raise ValueError(f"copolicy_act.backbone_norm: expected one of {BACKBONE_NORMS}, got {self.backbone_norm!r}")
        if self.chunk_size != 1 or self.n_action_steps != 1:
            raise ValueError(
                f"copolicy_act predicts one strike: needs chunk_size = n_action_steps = 1, got {self.chunk_size}, {self.n_action_steps}"
            )
        if self.backbone_norm == "group" and self.pretrained_backbone_weights:
            raise ValueError(
                "copolicy_act: backbone_norm 'group' replaces the batch norm of pretrained weights; use 'frozen_batch' with them"
            )

    @property
    def action_space(self) -> str:
        """Always "strike": ACT here predicts the task-space strike."""
        return "strike"

    @property
    def horizon(self) -> int:
        """Steps of the learned target per sample (the trainer's name for the chunk)."""
        return self.chunk_size

    @property
    def action_key(self) -> str:
        """The dataset feature this policy learns (the trainer feeds it to the policy as `action`)."""
        from pipeline.dataset.layout import STRIKE_KEY

        return STRIKE_KEY
