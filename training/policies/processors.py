"""Pre/post-processing shared by the copolicy policies: normalisation from dataset stats outside the model."""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import (
    AddBatchDimensionProcessorStep,
    DeviceProcessorStep,
    NormalizerProcessorStep,
    PolicyAction,
    PolicyProcessorPipeline,
    RenameObservationsProcessorStep,
    UnnormalizerProcessorStep,
)
from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action
from lerobot.utils.constants import POLICY_POSTPROCESSOR_DEFAULT_NAME, POLICY_PREPROCESSOR_DEFAULT_NAME


def constant_features_unscaled(stats: dict[str, dict], min_spread: float = 1e-6) -> dict[str, dict]:
    """`stats` with unit spread for every entry that did not vary in the data (std, or max - min,
    below `min_spread`): such an entry normalises to x - mean instead of (x - mean) / 1e-8.

    Training is unchanged (there x == mean, so it is 0 either way), but an input the data never
    varied no longer explodes when it does change: c's `tube5.present` is 1 in every fixed-rack
    demonstration, and on a 5-tube rack it became -1e8 and sent GMP's strike 10^6 m away (E-050).
    """
    out = {}
    for key, entry in stats.items():
        entry = dict(entry)
        if "std" in entry:
            std = torch.as_tensor(entry["std"], dtype=torch.float32)
            entry["std"] = torch.where(std < min_spread, torch.ones_like(std), std)
        if "min" in entry and "max" in entry:
            low, high = torch.as_tensor(entry["min"], dtype=torch.float32), torch.as_tensor(entry["max"], dtype=torch.float32)
            entry["max"] = torch.where(high - low < min_spread, low + 1.0, high)
        out[key] = entry
    return out


def make_segment_processors(
    config, dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None
) -> tuple[PolicyProcessorPipeline[dict[str, Any], dict[str, Any]], PolicyProcessorPipeline[PolicyAction, PolicyAction]]:
    """Pre: batch dim, device, mean/std normalisation of state, env state and action (images stay
    in [0, 1]). Post: unnormalise actions, back to CPU."""
    pre = [
        RenameObservationsProcessorStep(rename_map={}),
        AddBatchDimensionProcessorStep(),
        DeviceProcessorStep(device=config.device),
        NormalizerProcessorStep(
            features={**config.input_features, **config.output_features},
            norm_map=config.normalization_mapping,
            stats=dataset_stats,
            device=config.device,
        ),
    ]
    post = [
        UnnormalizerProcessorStep(features=config.output_features, norm_map=config.normalization_mapping, stats=dataset_stats),
        DeviceProcessorStep(device="cpu"),
    ]
    return (
        PolicyProcessorPipeline[dict[str, Any], dict[str, Any]](steps=pre, name=POLICY_PREPROCESSOR_DEFAULT_NAME),
        PolicyProcessorPipeline[PolicyAction, PolicyAction](
            steps=post,
            name=POLICY_POSTPROCESSOR_DEFAULT_NAME,
            to_transition=policy_action_to_transition,
            to_output=transition_to_policy_action,
        ),
    )
