"""One shared base for the fields and checks of the one-frame segment policies (GMP, BC, GP2E)."""

import dataclasses

import pytest
from lerobot.configs.policies import PreTrainedConfig

from training.policies.bc.configuration_bc import BCConfig
from training.policies.gmp import GMPConfig
from training.policies.gp2e.configuration_gp2e import GP2EConfig
from training.policies.segment_config import SegmentPolicyConfig

CONFIGS = [(GMPConfig, "gmp"), (BCConfig, "bc"), (GP2EConfig, "gp2e")]
SHARED = {f.name for f in dataclasses.fields(SegmentPolicyConfig)} - {f.name for f in dataclasses.fields(PreTrainedConfig)}


@pytest.mark.parametrize("config_cls, name", CONFIGS)
def test_the_shared_fields_are_declared_once_and_checked_in_the_policy_s_name(config_cls, name):
    assert {"horizon", "mode", "action_space", "aux_pose_weight", "image_size", "optimizer_lr"} <= SHARED
    assert not SHARED & set(config_cls.__dict__.get("__annotations__", {}))  # nothing re-declared by hand
    assert config_cls.policy_name == name and config_cls(device="cpu", push_to_hub=False).horizon == 32
    with pytest.raises(ValueError, match=rf"{name}\.mode: expected one of"):
        config_cls(device="cpu", push_to_hub=False, mode="teleport")
    with pytest.raises(ValueError, match=rf"{name}\.n_action_steps must be in \[1, horizon=8\], got 9"):
        config_cls(device="cpu", push_to_hub=False, horizon=8, n_action_steps=9)
    with pytest.raises(ValueError, match=rf"{name}\.action_space: expected one of"):
        config_cls(device="cpu", push_to_hub=False, action_space="torque")
