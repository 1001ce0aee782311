"""ACT baseline: LeRobot's ACTPolicy (ResNet-18 backbone, transformer encoder-decoder, CVAE
objective) over the task-space strike with a one-step chunk, trained from scratch. CPU sizes
and the learning rate are set in `training.registry`."""

from training.policies.act.configuration_act import CopolicyACTConfig
from training.policies.act.modeling_act import CopolicyACTPolicy

__all__ = ["CopolicyACTConfig", "CopolicyACTPolicy"]
