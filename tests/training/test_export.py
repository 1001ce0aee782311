"""`copolicy export --format onnx`: the graph ONNX Runtime runs matches the eager policy."""

import json

import numpy as np
import pytest
import torch

from copolicy.cli import main
from evaluation.controllers import Observation, PolicyController
from infra.onnx_runtime import cpu_session
from training.export import EXPORT_INFO, ONNX_FILE, ExportConfig, export_graph, export_onnx, run_session


def test_an_exported_gmp_runs_in_onnx_runtime_like_the_checkpoint(tiny_checkpoint, tmp_path, capsys):
    out = tmp_path / "onnx"
    assert main(["export", "--checkpoint", str(tiny_checkpoint), "--format", "onnx", "--out", str(out)]) == 0
    assert "max |onnxruntime - eager|" in capsys.readouterr().out
    info = json.loads((out / EXPORT_INFO).read_text())
    assert info["policy"] == "gmp" and info["verified"]["max_abs_error"] <= 1e-4
    assert (out / "policy_preprocessor.json").exists() and (out / "policy_postprocessor.json").exists()
    # a real observation through the checkpoint's own processors: eager and ONNX Runtime agree
    controller = PolicyController(tiny_checkpoint)
    rng = np.random.default_rng(0)
    observation = Observation(rng.integers(0, 256, (128, 128, 3), dtype=np.uint8), rng.normal(0, 0.3, 12), np.zeros(53))
    batch = controller._batch(observation)
    onnx_action = run_session(
        cpu_session(out / ONNX_FILE),
        *(batch[k].numpy() for k in ("observation.images.ego", "observation.state", "observation.environment_state")),
    )
    assert np.allclose(controller.post(torch.from_numpy(onnx_action))[0].numpy(), controller.predict(observation), atol=1e-4)
    assert info["output"]["action"] == ["batch", *onnx_action.shape[1:]]


def test_export_refuses_what_it_cannot_reproduce(tiny_checkpoint, built_dataset, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.trainer import TrainConfig, build_policy

    with pytest.raises(RuntimeError, match="differs from the eager model.*nothing written"):
        export_onnx(tiny_checkpoint, tmp_path / "strict", ExportConfig(tolerance=1e-12))
    assert not (tmp_path / "strict").exists() and not list(tmp_path.glob(".*partial"))
    small = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}
    privileged, _, _, _ = build_policy(
        TrainConfig(policy="gmp_privileged", overrides=small), LeRobotDatasetMetadata("copolicy/chime", root=built_dataset[0])
    )
    with pytest.raises(ValueError, match="not a one-pass image policy"):
        export_graph(privileged, tmp_path / "p.onnx")


def test_a_transformer_token_policy_exports_too(built_dataset, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    from training.trainer import TrainConfig, build_policy

    policy, _, _, _ = build_policy(TrainConfig(policy="bc_tokens"), LeRobotDatasetMetadata("copolicy/chime", root=built_dataset[0]))
    policy.eval()  # eval mode is where torch takes the fused encoder kernel that ONNX lacks
    error, shapes = export_graph(policy, tmp_path / "tokens.onnx")
    assert error <= 1e-4 and shapes["action"] == ["batch", 1, 8]
    assert torch.backends.mha.get_fastpath_enabled()  # restored after the export
