"""`copolicy export --format onnx`: a trained one-pass policy as an ONNX graph for ONNX Runtime.

The graph is the policy's `predict_action_chunk` on normalised inputs, exactly what the model
computes between LeRobot's pre- and post-processors: inputs `image` (B, 3, H, W) float in
[0, 1], `state` (B, 12) and `env_state` (B, 53) mean/std-normalised; output `action` (B, T, A)
normalised (strike-space policies: T = 1, A = 8). The processors stay beside the graph, as
LeRobot keeps them beside the weights: the export directory holds `model.onnx`, a copy of the
checkpoint's processor files (`policy_preprocessor.json`, `policy_postprocessor.json` and their
stats), and `export.json` with the names, shapes and the measured agreement with the eager
model. The export is refused when ONNX Runtime's outputs differ from the eager model's by more
than `tolerance` on the verification inputs. Diffusion Policy samples iteratively and is not
exported.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from infra.atomic import atomic_write_json
from infra.onnx_runtime import cpu_session
from infra.outputs import atomic_output
from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, STATE_KEY

ONNX_FILE, EXPORT_INFO = "model.onnx", "export.json"
INPUT_NAMES, OUTPUT_NAME = ("image", "state", "env_state"), "action"
PROCESSOR_GLOBS = ("policy_preprocessor*", "policy_postprocessor*")
EXPORTABLE_HEADS = ("MixtureDensityHead", "MSEHead")


def exportable(policy) -> bool:
    """A one-pass segment policy (one of `EXPORTABLE_HEADS` on its latent) that reads only its inputs."""
    from training.policies.segment import SegmentPolicyMixin

    return isinstance(policy, SegmentPolicyMixin) and type(policy.head).__name__ in EXPORTABLE_HEADS and not policy.config.privileged_pose


@dataclass(frozen=True)
class ExportConfig:
    """ONNX export settings: opset, the largest |onnxruntime - eager| allowed (normalised units), verification
    inputs and their seed."""

    opset: int = 17
    tolerance: float = 1e-4  # max |onnxruntime - eager| on the verification inputs, normalised units
    verify_samples: int = 8
    seed: int = 0


class ChunkGraph(nn.Module):
    """(image, state, env_state) -> the policy's normalised action chunk, one forward pass."""

    def __init__(self, policy: nn.Module):
        super().__init__()
        self.policy = policy

    def forward(self, image: torch.Tensor, state: torch.Tensor, env_state: torch.Tensor) -> torch.Tensor:
        """The normalised action chunk (B, H, A) of normalised inputs: image (B, 3, H, W), state (B, 12), env
        state (B, 53)."""
        return self.policy.predict_action_chunk({IMAGE_KEY: image, STATE_KEY: state, ENV_KEY: env_state})


def verification_inputs(policy, n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """`n` inputs of the graph's shapes: images uniform in [0, 1], normalised state and env ~ N(0, 1)."""
    g = torch.Generator().manual_seed(seed)
    image_shape = policy.config.image_features[policy.image_key].shape
    state_dim = policy.config.robot_state_feature.shape[0]
    env_dim = policy.config.env_state_feature.shape[0]
    return (torch.rand((n, *image_shape), generator=g), torch.randn((n, state_dim), generator=g), torch.randn((n, env_dim), generator=g))


def run_session(session, image: np.ndarray, state: np.ndarray, env_state: np.ndarray) -> np.ndarray:
    """The exported graph's output for one batch of inputs, run by an ONNX Runtime `session`."""
    return session.run([OUTPUT_NAME], dict(zip(INPUT_NAMES, (image, state, env_state))))[0]


def export_graph(policy, path: Path | str, config: ExportConfig = ExportConfig()) -> tuple[float, dict]:
    """Write `policy`'s `ChunkGraph` to the ONNX file `path`, run it with ONNX Runtime on the
    verification inputs and return (max |onnxruntime - eager|, the inputs' and output's shapes).
    Raises (and removes the file) above `config.tolerance`."""
    if not exportable(policy):
        raise ValueError(
            f"{policy.name} is not a one-pass image policy ({type(policy).__name__}); export supports gmp*, bc_* and gp2e "
            "checkpoints, not diffusion or the privileged reference"
        )
    graph = ChunkGraph(policy).eval()
    inputs = verification_inputs(policy, config.verify_samples, config.seed)
    fastpath = torch.backends.mha.get_fastpath_enabled()
    torch.backends.mha.set_fastpath_enabled(False)  # the fused transformer-encoder kernel (eval mode) has no ONNX form
    try:
        torch.onnx.export(
            graph,
            tuple(x[:1] for x in inputs),
            str(path),
            input_names=list(INPUT_NAMES),
            output_names=[OUTPUT_NAME],
            dynamic_axes={name: {0: "batch"} for name in (*INPUT_NAMES, OUTPUT_NAME)},
            opset_version=config.opset,
            dynamo=False,
        )
    finally:
        torch.backends.mha.set_fastpath_enabled(fastpath)
    with torch.no_grad():
        eager = graph(*inputs).numpy()
    error = float(np.abs(eager - run_session(cpu_session(path), *(x.numpy() for x in inputs))).max())
    if not error <= config.tolerance:
        Path(path).unlink()
        raise RuntimeError(f"{policy.name}: ONNX Runtime differs from the eager model by {error:.2e} > tolerance {config.tolerance:.0e}")
    shapes = {**{name: ["batch", *x.shape[1:]] for name, x in zip(INPUT_NAMES, inputs)}, OUTPUT_NAME: ["batch", *eager.shape[1:]]}
    return error, shapes


def export_onnx(checkpoint: Path | str, out: Path | str, config: ExportConfig = ExportConfig()) -> dict:
    """Export `checkpoint` (a run or model directory) to the directory `out` (replaced
    atomically; nothing is written if verification fails); returns `export.json`'s content."""
    from training.checkpoints import load_checkpoint

    loaded = load_checkpoint(checkpoint)
    model_dir = loaded.model_dir
    with atomic_output(out, "export", inputs=[checkpoint]) as tmp:
        try:
            error, shapes = export_graph(loaded.policy, tmp / ONNX_FILE, config)
        except (ValueError, RuntimeError) as exc:
            raise type(exc)(f"{checkpoint}: {exc}; nothing written") from None
        for pattern in PROCESSOR_GLOBS:
            for file in model_dir.glob(pattern):
                shutil.copy2(file, tmp / file.name)
        info = {
            "policy": loaded.spec.name,
            "checkpoint": str(model_dir),
            "format": "onnx",
            "opset": config.opset,
            "inputs": {name: shapes[name] for name in INPUT_NAMES},
            "output": {OUTPUT_NAME: shapes[OUTPUT_NAME]},
            "inputs_are": "normalised by policy_preprocessor (image in [0, 1]); the output is unnormalised by policy_postprocessor",
            "verified": {"samples": config.verify_samples, "seed": config.seed, "max_abs_error": error, "tolerance": config.tolerance},
        }
        atomic_write_json(tmp / EXPORT_INFO, info)
    return info
