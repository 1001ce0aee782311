"""Normalisation statistics (training/policies/processors.py)."""

import numpy as np
import torch
from lerobot.configs.types import FeatureType, NormalizationMode, PolicyFeature
from lerobot.processor import NormalizerProcessorStep

from training.policies.processors import constant_features_unscaled


def test_an_input_constant_in_the_data_is_centred_not_blown_up_when_it_changes():
    stats = {
        "observation.environment_state": {
            "mean": np.array([1.0, 0.3]),
            "std": np.array([0.0, 0.2]),  # entry 0 never varied (a tube slot every training rack fills)
            "min": np.array([1.0, 0.0]),
            "max": np.array([1.0, 1.0]),
        }
    }
    fixed = constant_features_unscaled(stats)
    env = fixed["observation.environment_state"]
    assert np.allclose(env["std"], [1.0, 0.2]) and np.allclose(env["max"], [2.0, 1.0]) and np.allclose(env["min"], [1.0, 0.0])
    feature = {"observation.environment_state": PolicyFeature(type=FeatureType.ENV, shape=(2,))}
    norm = {FeatureType.ENV: NormalizationMode.MEAN_STD}
    x = {"observation.environment_state": torch.tensor([[0.0, 0.5]])}  # the slot is empty on a smaller rack
    raw = NormalizerProcessorStep(features=feature, norm_map=norm, stats=stats)._normalize_observation(x, inverse=False)
    safe = NormalizerProcessorStep(features=feature, norm_map=norm, stats=fixed)._normalize_observation(x, inverse=False)
    assert raw["observation.environment_state"][0, 0] < -1e7  # LeRobot's eps: (0 - 1) / 1e-8
    assert torch.allclose(safe["observation.environment_state"], torch.tensor([[-1.0, 1.0]]))
    x_train = {"observation.environment_state": torch.tensor([[1.0, 0.5]])}  # a training value: identical either way
    same = [
        s._normalize_observation(x_train, inverse=False)["observation.environment_state"]
        for s in (
            NormalizerProcessorStep(features=feature, norm_map=norm, stats=stats),
            NormalizerProcessorStep(features=feature, norm_map=norm, stats=fixed),
        )
    ]
    assert torch.equal(same[0], same[1])
