"""Named policy variants: the config class, its modeling/processor, and fixed overrides.

A table, not a factory of if/elif: adding a baseline is one entry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from lerobot.configs.types import NormalizationMode


@dataclass(frozen=True)
class PolicySpec:
    """`overrides` are config fields fixed when the policy is built for training.
    `checkpoint_of` names another entry whose trained weights this variant loads, with
    `inference_overrides` applied to the saved config (e.g. DDIM-10 sampling of a DDPM-trained model)."""

    name: str
    make: Callable[[], tuple[type, type, Callable]]  # -> (config class, policy class, processor factory)
    overrides: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    checkpoint_of: str | None = None
    inference_overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def trained_as(self) -> str:
        return self.checkpoint_of or self.name


def _gmp():
    from training.policies.gmp import GMPConfig, GMPPolicy, make_gmp_pre_post_processors

    return GMPConfig, GMPPolicy, make_gmp_pre_post_processors


def _bc():
    from training.policies.bc import BCConfig, BCPolicy, make_bc_pre_post_processors

    return BCConfig, BCPolicy, make_bc_pre_post_processors


def _diffusion():
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
    from lerobot.policies.diffusion.processor_diffusion import make_diffusion_pre_post_processors

    from training.policies.diffusion import SegmentDiffusionPolicy

    return DiffusionConfig, SegmentDiffusionPolicy, make_diffusion_pre_post_processors


def _gp2e():
    from training.policies.gp2e import GP2EConfig, GP2EPolicy, make_gp2e_pre_post_processors

    return GP2EConfig, GP2EPolicy, make_gp2e_pre_post_processors


# Diffusion Policy at CPU size: one observation step, the same H=32 segment as every policy, a
# (64, 128, 256) U-Net, ResNet-18 (random init, GroupNorm) image encoder, DDPM with 100 steps for
# training and sampling; env state (note plan + constraints) min-max normalised like the state.
DIFFUSION_CPU = {
    "n_obs_steps": 1, "horizon": 32, "n_action_steps": 32, "drop_n_last_frames": 0,
    "down_dims": (64, 128, 256), "diffusion_step_embed_dim": 64, "crop_shape": None,
    "pretrained_backbone_weights": None, "use_group_norm": True,
    "noise_scheduler_type": "DDPM", "num_train_timesteps": 100, "num_inference_steps": 100,
    "optimizer_lr": 3e-4, "optimizer_weight_decay": 1e-4,
    "normalization_mapping": {"VISUAL": NormalizationMode.MEAN_STD, "STATE": NormalizationMode.MIN_MAX, "ENV": NormalizationMode.MIN_MAX, "ACTION": NormalizationMode.MIN_MAX},
}

# The task-space strike (pipeline.teleop.strike), rendered to joints by the robot's own IK at
# execution: on the validation suite it took GMP from Acc_a 0.00 (dense joint segment) to 0.33 at
# the same data and steps (README, "What was tried"). Every copolicy policy learns it; LeRobot's
# Diffusion Policy keeps the joint segment (its U-Net needs a temporal axis).
STRIKE = {"action_space": "strike", "horizon": 1, "n_action_steps": 1}
# Training-only perception loss on the recorded rack pose (read out linearly from the image
# feature): at 3,000 steps weight 1 took GMP from 0.38 to 0.55 on the validation suite, and
# weight 10 its touch point from 7.4 to 5.6 mm (README rows 12 and 21). Given to every policy
# with a separate image encoder (GMP and its ablations, BC), as the same tuning effort.
AUX = {"aux_pose_weight": 10.0}
# The mixture head acts on its expectation sum_k pi_k mu_k (one of the paper's two rules): on the
# validation suite it struck 0.91 against 0.88 for the most likely component's mean, the same
# three checkpoints (paired +0.055 [-0.005, +0.116], n = 180; README row 40). Every GMP variant with
# the mixture head uses it; `gmp_mode` keeps the other rule measurable.
MIXTURE_MEAN = {"inference": "mean"}

POLICIES: dict[str, PolicySpec] = {
    s.name: s
    for s in (
        PolicySpec("gmp", _gmp, {**STRIKE, **AUX}, "GSA encoder + K=6 mixture-density head (the paper's GMP) over the task-space strike",
                   inference_overrides=MIXTURE_MEAN),
        PolicySpec("gmp_mode", _gmp, {**STRIKE, **AUX}, "the GMP checkpoint acting on the most likely component's mean (the paper's other rule)",
                   checkpoint_of="gmp", inference_overrides={"inference": "mode"}),
        PolicySpec("gmp_no_swin", _gmp, {**STRIKE, **AUX, "use_swin": False}, "ablation: no Swin (global) stream; queries from the local stream",
                   inference_overrides=MIXTURE_MEAN),
        PolicySpec("gmp_no_densenet", _gmp, {**STRIKE, **AUX, "use_densenet": False}, "ablation: no DenseNet (local) stream; keys/values from Swin",
                   inference_overrides=MIXTURE_MEAN),
        PolicySpec("gmp_no_gsa", _gmp, {**STRIKE, **AUX, "use_gsa": False}, "ablation: plain fusion of the pooled streams instead of guided attention",
                   inference_overrides=MIXTURE_MEAN),
        PolicySpec("gmp_mse", _gmp, {**STRIKE, **AUX, "head": "mse"}, "ablation: MSE regression head instead of the mixture"),
        PolicySpec("gmp_joints", _gmp, AUX, "representation ablation: GMP over the dense H x 12 joint segment", inference_overrides=MIXTURE_MEAN),
        PolicySpec("gmp_privileged", _gmp, {**STRIKE, "privileged_pose": True},
                   "ladder reference, not a policy: GMP's head and training on the recorded rack pose instead of the frame",
                   inference_overrides=MIXTURE_MEAN),
        PolicySpec("bc_resnet", _bc, {**STRIKE, **AUX, "encoder": "resnet"}, "RH20T-style BC: ResNet-18 encoder + MSE"),
        PolicySpec("bc_tokens", _bc, {**STRIKE, **AUX, "encoder": "tokens"}, "DROID-adapted BC: patch tokens + transformer encoder + MSE"),
        PolicySpec("diffusion", _diffusion, DIFFUSION_CPU, "LeRobot Diffusion Policy: CNN U-Net, DDPM, 100 sampling steps"),
        PolicySpec("diffusion_ddim10", _diffusion, DIFFUSION_CPU, "the diffusion checkpoint sampled with DDIM in 10 steps",
                   checkpoint_of="diffusion", inference_overrides={"noise_scheduler_type": "DDIM", "num_inference_steps": 10}),
        PolicySpec("gp2e", _gp2e, STRIKE, "ManiSkill2-1st (GP2E recipe): joint self-attention BC, chunk pre-training then keyframe fine-tuning"),
    )
}


def policy_spec(name: str) -> PolicySpec:
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {sorted(POLICIES)}")
    return POLICIES[name]
