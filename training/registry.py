"""Named policy variants: the config class, its modeling/processor, and fixed overrides.

A table, not a factory of if/elif: adding a baseline is one entry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class PolicySpec:
    """`overrides` are config fields fixed when the policy is built for training.
    `checkpoint_of` names another entry whose trained weights this variant loads, with
    `inference_overrides` applied to the saved config (e.g. DDIM-10 sampling of a DDPM-trained model).
    `channels_last`: train with channels-last weights and frames, a memory layout only (the same
    computation): on a 2-core AVX2 CPU a ResNet-18 policy's step took 1.26-1.43x less time, GMP's
    1.14x more (benchmarks/train_step.py, experiment E-047)."""

    name: str
    make: Callable[[], tuple[type, type, Callable]]  # -> (config class, policy class, processor factory)
    overrides: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    checkpoint_of: str | None = None
    inference_overrides: dict[str, Any] = field(default_factory=dict)
    channels_last: bool = False

    @property
    def trained_as(self) -> str:
        """The registry name whose checkpoints this variant loads (itself unless `checkpoint_of`)."""
        return self.checkpoint_of or self.name


def _gmp():
    from training.policies.gmp import GMPConfig, GMPPolicy, make_gmp_pre_post_processors

    return GMPConfig, GMPPolicy, make_gmp_pre_post_processors


def _bc():
    from training.policies.bc import BCConfig, BCPolicy, make_bc_pre_post_processors

    return BCConfig, BCPolicy, make_bc_pre_post_processors


def _diffusion():
    from lerobot.policies.diffusion.processor_diffusion import make_diffusion_pre_post_processors

    from training.policies.diffusion import CopolicyDiffusionConfig, SegmentDiffusionPolicy

    return CopolicyDiffusionConfig, SegmentDiffusionPolicy, make_diffusion_pre_post_processors


def _act():
    from lerobot.policies.act.processor_act import make_act_pre_post_processors

    from training.policies.act import CopolicyACTConfig, CopolicyACTPolicy

    return CopolicyACTConfig, CopolicyACTPolicy, make_act_pre_post_processors


def _gp2e():
    from training.policies.gp2e import GP2EConfig, GP2EPolicy, make_gp2e_pre_post_processors

    return GP2EConfig, GP2EPolicy, make_gp2e_pre_post_processors


# Diffusion Policy at CPU size (Chi et al.'s CNN recipe): one observation step, ResNet-18 (random
# init, GroupNorm) + spatial softmax, FiLM-conditioned U-Net, DDPM with 100 steps for training and
# sampling, EMA of the weights (power 0.75, CopolicyDiffusionConfig); no random crop (every policy
# gets the same random-shift augmentation, train.image_shift_px).
DIFFUSION_CPU = {
    "n_obs_steps": 1,
    "drop_n_last_frames": 0,
    "crop_shape": None,
    "pretrained_backbone_weights": None,
    "use_group_norm": True,
    "noise_scheduler_type": "DDPM",
    "num_train_timesteps": 100,
    "num_inference_steps": 100,
    "optimizer_lr": 3e-4,
    "optimizer_weight_decay": 1e-4,
}
# Over the strike (the target every copolicy policy predicts) the U-Net runs on the strike tiled
# over 4 steps with two levels (LeRobot's check: horizon % 2**len(down_dims) == 0).
DIFFUSION_STRIKE = {
    **DIFFUSION_CPU,
    "action_space": "strike",
    "horizon": 4,
    "n_action_steps": 4,
    "down_dims": (128, 256),
    "diffusion_step_embed_dim": 128,
}
# The representation ablation: LeRobot's dense H = 32 joint segment, a (64, 128, 256) U-Net.
DIFFUSION_JOINTS = {
    **DIFFUSION_CPU,
    "action_space": "joints",
    "horizon": 32,
    "n_action_steps": 32,
    "down_dims": (64, 128, 256),
    "diffusion_step_embed_dim": 64,
}
DDIM10 = {"noise_scheduler_type": "DDIM", "num_inference_steps": 10}
# ACT from scratch over the strike: LeRobot's sizes (dim 512, 4 encoder layers, CVAE with kl_weight 10),
# one-step chunk, trainable GroupNorm in the backbone (CopolicyACTConfig), lr 1e-4 for all weights
# (LeRobot's 1e-5 is for a pretrained backbone).
ACT_CPU = {
    "chunk_size": 1,
    "n_action_steps": 1,
    "pretrained_backbone_weights": None,
    "backbone_norm": "group",
    "optimizer_lr": 1e-4,
    "optimizer_lr_backbone": 1e-4,
    "optimizer_weight_decay": 1e-4,
}

# The task-space strike (pipeline.teleop.strike), rendered to joints by the robot's own IK at
# execution: on the validation suite it took GMP from Acc_a 0.00 (dense joint segment) to 0.33 at
# the same data and steps (E-007, E-008). Every policy of the comparison learns it
# (Diffusion Policy tiled over its U-Net's time axis, ACT as a chunk of one).
STRIKE = {"action_space": "strike", "horizon": 1, "n_action_steps": 1}
# Training-only perception loss on the recorded rack pose (read out linearly from the image
# feature, training.policies.read_outs): at 3,000 steps weight 1 took GMP from 0.38 to 0.55 on the
# validation suite, and weight 10 its touch point from 7.4 to 5.6 mm (E-012, E-021).
# Every image policy gets it, with the same weight and the perception set (issue #28).
AUX = {"aux_pose_weight": 10.0}
# The mixture head acts on its expectation sum_k pi_k mu_k (one of the paper's two rules): on the
# validation suite it struck 0.91 against 0.88 for the most likely component's mean, the same
# three checkpoints (paired +0.055 [-0.005, +0.116], n = 180; E-040). Every GMP variant with
# the mixture head uses it; `gmp_mode` keeps the other rule measurable.
MIXTURE_MEAN = {"inference": "mean"}

POLICIES: dict[str, PolicySpec] = {
    s.name: s
    for s in (
        PolicySpec(
            "gmp",
            _gmp,
            {**STRIKE, **AUX},
            "GSA encoder + K=6 mixture-density head (the paper's GMP) over the task-space strike",
            inference_overrides=MIXTURE_MEAN,
        ),
        PolicySpec(
            "gmp_mode",
            _gmp,
            {**STRIKE, **AUX},
            "the GMP checkpoint acting on the most likely component's mean (the paper's other rule)",
            checkpoint_of="gmp",
            inference_overrides={"inference": "mode"},
        ),
        PolicySpec(
            "gmp_no_swin",
            _gmp,
            {**STRIKE, **AUX, "use_swin": False},
            "ablation: no Swin (global) stream; queries from the local stream",
            inference_overrides=MIXTURE_MEAN,
        ),
        PolicySpec(
            "gmp_no_densenet",
            _gmp,
            {**STRIKE, **AUX, "use_densenet": False},
            "ablation: no DenseNet (local) stream; keys/values from Swin",
            inference_overrides=MIXTURE_MEAN,
        ),
        PolicySpec(
            "gmp_no_gsa",
            _gmp,
            {**STRIKE, **AUX, "use_gsa": False},
            "ablation: plain fusion of the pooled streams instead of guided attention",
            inference_overrides=MIXTURE_MEAN,
        ),
        PolicySpec("gmp_mse", _gmp, {**STRIKE, **AUX, "head": "mse"}, "ablation: MSE regression head instead of the mixture"),
        PolicySpec(
            "gmp_joints", _gmp, AUX, "representation ablation: GMP over the dense H x 12 joint segment", inference_overrides=MIXTURE_MEAN
        ),
        PolicySpec(
            "gmp_privileged",
            _gmp,
            {**STRIKE, "privileged_pose": True},
            "ladder reference, not a policy: GMP's head and training on the recorded rack pose instead of the frame",
            inference_overrides=MIXTURE_MEAN,
        ),
        PolicySpec("bc_resnet", _bc, {**STRIKE, **AUX, "encoder": "resnet"}, "RH20T-style BC: ResNet-18 encoder + MSE", channels_last=True),
        PolicySpec("bc_tokens", _bc, {**STRIKE, **AUX, "encoder": "tokens"}, "DROID-adapted BC: patch tokens + transformer encoder + MSE"),
        PolicySpec(
            "diffusion",
            _diffusion,
            {**DIFFUSION_STRIKE, **AUX},
            "LeRobot Diffusion Policy over the task-space strike: CNN U-Net, DDPM, 100 sampling steps, EMA",
            channels_last=True,
        ),
        PolicySpec(
            "diffusion_ddim10",
            _diffusion,
            {**DIFFUSION_STRIKE, **AUX},
            "the diffusion checkpoint sampled with DDIM in 10 steps",
            checkpoint_of="diffusion",
            inference_overrides=DDIM10,
        ),
        PolicySpec(
            "diffusion_joints",
            _diffusion,
            {**DIFFUSION_JOINTS, **AUX},
            "representation ablation: Diffusion Policy over the dense H x 12 joint segment",
            channels_last=True,
        ),
        PolicySpec(
            "act", _act, {**ACT_CPU, **AUX}, "LeRobot ACT over the task-space strike (chunk of one), from scratch, GroupNorm backbone"
        ),
        PolicySpec(
            "gp2e",
            _gp2e,
            {**STRIKE, **AUX},
            "ManiSkill2-1st (GP2E recipe): joint self-attention BC, chunk pre-training then keyframe fine-tuning",
        ),
    )
}


def policy_spec(name: str) -> PolicySpec:
    """The registry entry `name`; ValueError naming the known ones otherwise."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {sorted(POLICIES)}")
    return POLICIES[name]
