"""Named policy variants: the config class, its modeling/processor, and fixed overrides.

A table, not a factory of if/elif: adding a baseline is one entry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable


@dataclass(frozen=True)
class PolicySpec:
    name: str
    make: Callable[[], tuple[type, type, Callable]]  # -> (config class, policy class, processor factory)
    overrides: dict[str, Any] = field(default_factory=dict)
    description: str = ""


def _gmp():
    from training.policies.gmp import GMPConfig, GMPPolicy, make_gmp_pre_post_processors

    return GMPConfig, GMPPolicy, make_gmp_pre_post_processors


def _bc():
    from training.policies.bc import BCConfig, BCPolicy, make_bc_pre_post_processors

    return BCConfig, BCPolicy, make_bc_pre_post_processors


POLICIES: dict[str, PolicySpec] = {
    s.name: s
    for s in (
        PolicySpec("gmp", _gmp, {}, "GSA encoder + K=6 mixture-density head (the paper's GMP)"),
        PolicySpec("gmp_no_swin", _gmp, {"use_swin": False}, "ablation: no Swin (global) stream; queries from the local stream"),
        PolicySpec("gmp_no_densenet", _gmp, {"use_densenet": False}, "ablation: no DenseNet (local) stream; keys/values from Swin"),
        PolicySpec("gmp_no_gsa", _gmp, {"use_gsa": False}, "ablation: plain fusion of the pooled streams instead of guided attention"),
        PolicySpec("gmp_mse", _gmp, {"head": "mse"}, "ablation: MSE regression head instead of the mixture"),
        PolicySpec("bc_resnet", _bc, {"encoder": "resnet"}, "RH20T-style BC: ResNet-18 encoder + MSE"),
        PolicySpec("bc_tokens", _bc, {"encoder": "tokens"}, "DROID-adapted BC: patch tokens + transformer encoder + MSE"),
    )
}


def policy_spec(name: str) -> PolicySpec:
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected one of {sorted(POLICIES)}")
    return POLICIES[name]
