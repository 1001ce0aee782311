"""Diffusion Policy baseline: LeRobot's DiffusionPolicy (ResNet-18 + GroupNorm + spatial softmax,
FiLM-conditioned CNN U-Net, DDPM) with a stateless one-call `predict_action_chunk`, so it is
evaluated through the same contract as every copolicy policy. Conditioning is LeRobot's own:
`observation.state`, the image feature and `observation.environment_state` (note plan +
constraints) form the U-Net's global condition. It learns the same task-space strike as every
copolicy policy (tiled over the U-Net's time axis) or, as a representation ablation, the dense
joint segment. CPU sizes are set in `training.registry`."""

from training.policies.diffusion.configuration_diffusion import CopolicyDiffusionConfig
from training.policies.diffusion.modeling_diffusion import SegmentDiffusionPolicy

__all__ = ["CopolicyDiffusionConfig", "SegmentDiffusionPolicy"]
