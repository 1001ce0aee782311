"""GMP configuration (LeRobot `PreTrainedConfig` subclass registered as "gmp")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig

from training.policies.gsa import GSAConfig
from training.policies.segment_config import SegmentPolicyConfig

HEADS = ("mdn", "mse")
INFERENCE = ("mode", "mean")


@PreTrainedConfig.register_subclass("gmp")
@dataclass
class GMPConfig(SegmentPolicyConfig):
    """Inputs: one egocentric frame, `observation.environment_state` (note plan + constraints) and
    `observation.state`; output: the action segment tau (horizon, action_dim) in one call.

    mode: "keyframe" trains on pre-action frames -> whole segment (executed open loop);
    "chunk" on any frame -> next `horizon` actions (executed receding-horizon); "refine" (strike
    action space only, see SegmentConfigMixin) on every frame of the approach -> the strike,
    re-called on each new frame.
    """

    policy_name: ClassVar[str] = "gmp"
    privileged_pose: bool = False  # ladder reference: perceive the recorded rack pose instead of the frame (not a policy)
    # GSA encoder (sizes for a CPU; larger for the paper profile)
    swin_dim: int = 32
    dense_growth: int = 12
    model_dim: int = 64
    attention_heads: int = 4
    use_swin: bool = True
    use_densenet: bool = True
    use_gsa: bool = True
    pool: str = "mean"  # "mean" or "keypoints" (spatial soft-argmax of the guided term)
    # conditioning and fusion
    cond_dim: int = 128
    fusion_dim: int = 256
    # head
    head: str = "mdn"
    num_components: int = 6  # K
    min_scale: float = 1e-3
    lowrank_rank: int = 0
    mean_weight: float = 10.0  # lambda in L = L_MDN + lambda·||sum pi mu - tau||^2 (E-043: 10 chosen over 1 and 100 on validation)
    inference: str = "mode"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name, value, allowed in (("head", self.head, HEADS), ("inference", self.inference, INFERENCE)):
            if value not in allowed:
                raise ValueError(f"gmp.{name}: expected one of {allowed}, got {value!r}")
        if self.n_obs_steps != 1:
            raise ValueError(f"gmp.n_obs_steps: GMP reads one frame, got {self.n_obs_steps}")
        if self.num_components < 1:
            raise ValueError(f"gmp.num_components must be >= 1, got {self.num_components}")
        self.gsa_config()  # validates the encoder sizes

    def gsa_config(self) -> GSAConfig:
        """The GSA encoder's config from this config's sizes and ablation switches (validated there)."""
        return GSAConfig(
            image_size=self.image_size,
            swin_dim=self.swin_dim,
            dense_growth=self.dense_growth,
            model_dim=self.model_dim,
            heads=self.attention_heads,
            use_swin=self.use_swin,
            use_densenet=self.use_densenet,
            use_gsa=self.use_gsa,
            pool=self.pool,
        )
