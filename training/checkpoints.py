"""Trained checkpoints: check a `copolicy train` output and load its policy with its processors.

A checkpoint is a run directory (its `model/`) or a model directory holding LeRobot's
`config.json`, `model.safetensors` and saved processors, plus `copolicy_policy.json` (registry
name, mode, seed). A registry variant (e.g. diffusion_ddim10) loads the weights of the policy it
was trained as, with its inference overrides applied to the saved config.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

from training.policies.contract import check_policy
from training.registry import PolicySpec, policy_spec
from training.trainer import RUN_INFO


class CheckpointError(ValueError):
    """A checkpoint directory is missing a file or does not match the requested policy."""


def model_dir_of(checkpoint: Path | str) -> Path:
    """`<run>/model` for a training run directory, or the directory itself if it holds a model."""
    checkpoint = Path(checkpoint)
    model_dir = checkpoint / "model" if (checkpoint / "model").is_dir() else checkpoint
    for name in ("config.json", "model.safetensors", RUN_INFO):
        if not (model_dir / name).is_file():
            raise CheckpointError(f"{model_dir}: no {name}; expected a `copolicy train` output (its model/ folder)")
    return model_dir


def checked_checkpoint(checkpoint: Path | str, policy: str | None = None):
    """(model dir, copolicy_policy.json contents, registry spec) after checking the files and that
    `policy` (default: the trained one) is a variant of the trained policy. Loads no weights."""
    model_dir = model_dir_of(checkpoint)
    try:
        info = json.loads((model_dir / RUN_INFO).read_text())
        trained = info["policy"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"{model_dir / RUN_INFO}: not a copolicy run record ({type(exc).__name__}: {exc}); re-run `copolicy train`"
        ) from None
    spec = policy_spec(policy or trained)
    if spec.trained_as != info["policy"]:
        raise CheckpointError(f"{model_dir}: trained as {info['policy']!r}; policy {spec.name!r} needs a {spec.trained_as!r} checkpoint")
    return model_dir, info, spec


def _load_config(config_cls, model_dir: Path):
    """`config_cls.from_pretrained(model_dir)` without its litter: LeRobot 0.4.4 re-serialises the
    config to a `NamedTemporaryFile(delete=False)` it never removes (one `/tmp/tmp*.json` per load,
    thousands per evaluation), so the load runs with the temp directory pointed at a scratch one
    that is removed afterwards."""
    with tempfile.TemporaryDirectory(prefix="copolicy-config-") as scratch:
        saved, tempfile.tempdir = tempfile.tempdir, scratch
        try:
            return config_cls.from_pretrained(model_dir)
        except Exception as exc:  # draccus / json errors of a damaged config.json
            raise CheckpointError(f"{model_dir / 'config.json'}: not a readable policy config ({type(exc).__name__}: {exc})") from None
        finally:
            tempfile.tempdir = saved


@dataclass
class LoadedCheckpoint:
    """A policy in eval mode, its pre/post processors, its config (inference overrides applied),
    `copolicy_policy.json`'s contents and the registry spec of the requested variant."""

    policy: object
    pre: object
    post: object
    config: object
    info: dict
    spec: PolicySpec
    model_dir: Path


def load_checkpoint(checkpoint: Path | str, policy: str | None = None, device: str = "cpu") -> LoadedCheckpoint:
    """Load `checkpoint` as the registry variant `policy` (default: the trained one) on `device`.
    A model.safetensors that cannot be read is an error naming the file."""
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.processor import PolicyProcessorPipeline
    from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action

    model_dir, info, spec = checked_checkpoint(checkpoint, policy)
    _, policy_cls, _ = spec.make()  # imports (and so registers) the config class
    config = _load_config(PreTrainedConfig, model_dir)
    for key, value in spec.inference_overrides.items():
        setattr(config, key, value)
    config.device = device
    try:
        model = policy_cls.from_pretrained(model_dir, config=config)
    except Exception as exc:  # safetensors raises its own error types for truncated or foreign files
        raise CheckpointError(f"{model_dir / 'model.safetensors'}: cannot load the weights ({type(exc).__name__}: {exc})") from None
    check_policy(model, spec.name)
    model.eval()
    pre = PolicyProcessorPipeline.from_pretrained(
        model_dir, config_filename="policy_preprocessor.json", overrides={"device_processor": {"device": device}}
    )
    post = PolicyProcessorPipeline.from_pretrained(
        model_dir,
        config_filename="policy_postprocessor.json",
        to_transition=policy_action_to_transition,
        to_output=transition_to_policy_action,
    )
    return LoadedCheckpoint(model, pre, post, config, info, spec, model_dir)
