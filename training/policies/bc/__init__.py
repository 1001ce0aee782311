"""Behaviour-cloning baselines with an MSE head over the whole segment (paper's RH20T-style and
DROID-adapted controls): `encoder="resnet"` (ResNet-18 from torchvision, random init) or
`encoder="tokens"` (patch tokens + transformer encoder). Same inputs, horizon and conditioning as GMP."""

from training.policies.bc.configuration_bc import BCConfig
from training.policies.bc.modeling_bc import BCPolicy
from training.policies.bc.processor_bc import make_bc_pre_post_processors

__all__ = ["BCConfig", "BCPolicy", "make_bc_pre_post_processors"]
