"""Configs that say what runs: every registered policy's optimizer preset is the AdamW the trainer
builds, and no config carries a learning-rate schedule (the schedule is the training recipe's,
recorded beside each saved model)."""

import pytest
import torch
from lerobot.optim.optimizers import AdamConfig, AdamWConfig

from training.registry import POLICIES
from training.trainer import make_optimizer


def _config(name):
    spec = POLICIES[name]
    config_cls = spec.make()[0]
    fields = set(config_cls.__dataclass_fields__)
    values = {k: v for k, v in {**spec.overrides, **spec.inference_overrides}.items() if k in fields}
    return config_cls(device="cpu", push_to_hub=False, **values)


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_the_trainer_builds_the_optimizer_the_config_names_and_no_config_claims_a_schedule(name):
    config = _config(name)
    preset = config.get_optimizer_preset()
    assert isinstance(preset, AdamWConfig) and config.get_scheduler_preset() is None
    assert preset.lr == config.optimizer_lr and preset.weight_decay == config.optimizer_weight_decay
    group = make_optimizer(torch.nn.Linear(3, 2), config, "foreach").param_groups[0]
    assert (group["lr"], group["betas"], group["eps"], group["weight_decay"]) == (preset.lr, preset.betas, preset.eps, preset.weight_decay)
    assert not {"warmup_steps", "decay_steps"} & set(type(config).__dataclass_fields__)


def test_an_optimizer_other_than_adamw_is_refused_by_name():
    config = _config("gmp")
    object.__setattr__(config, "get_optimizer_preset", lambda: AdamConfig())
    with pytest.raises(TypeError, match="GMPConfig.get_optimizer_preset\\(\\): the trainer runs AdamW, got AdamConfig"):
        make_optimizer(torch.nn.Linear(3, 2), config, "foreach")


def test_every_registered_policy_meets_the_contract_and_a_policy_that_does_not_is_named(built_dataset):
    """What the trainer and the controllers use of a policy (training/policies/contract.py), asked of
    every registry variant as built for the dataset, and the error for one that lacks a member."""
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.policies.contract import CopolicyPolicy, check_policy
    from training.registry import POLICIES
    from training.trainer import TrainConfig, build_policy

    meta = LeRobotDatasetMetadata("copolicy/chime", root=built_dataset[0])
    for name in POLICIES:
        policy, _, _, config = build_policy(TrainConfig(policy=name), meta)  # build_policy runs check_policy
        assert isinstance(policy, CopolicyPolicy), name
        assert config.mode in ("keyframe", "chunk", "refine") and config.training_stages(10)[-1].mode == config.mode, name

    class NoReadOuts(torch.nn.Module):
        config = policy.config
        image_key = "observation.image"

        def forward(self, batch):
            return batch

    with pytest.raises(TypeError, match=r"'bare'.*lacks predict_action_chunk, reset, image_feature, aux_heads"):
        check_policy(NoReadOuts(), "bare")
