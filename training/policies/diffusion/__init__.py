"""Diffusion Policy baseline: LeRobot's DiffusionPolicy (CNN U-Net, DDPM) unchanged, plus a
stateless one-call `predict_action_chunk` so it is evaluated through the same contract as every
copolicy policy. Conditioning is LeRobot's own: `observation.state`, the image features and
`observation.environment_state` (note plan + constraints) form the U-Net's global condition.
CPU sizes are set in `training.registry`."""

from training.policies.diffusion.modeling_diffusion import SegmentDiffusionPolicy

__all__ = ["SegmentDiffusionPolicy"]
