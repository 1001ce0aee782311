"""ManiSkill2-1st baseline: the GP2E recipe (Gao et al. 2023, first place in the ManiSkill2
soft-body track) adapted from point clouds to one RGB frame.

What is kept from the recipe: (1) a self-attention policy in which the observation tokens and
the task/proprioception tokens attend to each other in one transformer (not fused after the
encoder, as in `bc_tokens`), regressed with MSE; (2) its two-stage strategy: a general stage
first, then fine-tuning on the task's own distribution. Here stage 1 ("pretrain",
`pretrain_fraction` of the steps) trains on every frame of every demonstration -> the next H
actions (`chunk` samples, ~H x more data); stage 2 ("finetune") trains on the evaluation
distribution, pre-action keyframe -> whole segment, with the convolutional stem frozen and the
learning rate scaled by `finetune_lr_scale`. What is not kept: point-cloud input and the
per-task reward-based selection of the original.
"""

from training.policies.gp2e.configuration_gp2e import GP2EConfig
from training.policies.gp2e.modeling_gp2e import GP2EPolicy
from training.policies.gp2e.processor_gp2e import make_gp2e_pre_post_processors

__all__ = ["GP2EConfig", "GP2EPolicy", "make_gp2e_pre_post_processors"]
