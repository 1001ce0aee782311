"""A training run as a Ray task (`copolicy train --ray`): the same weights and metrics as a local run."""

import json

import pytest
import torch
from safetensors.torch import load_file

from copolicy.cli import main
from training.ray_train import train_on_ray
from training.trainer import TrainConfig, train

SMALL = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}


@pytest.mark.xdist_group("ray")  # one head per test session: the Ray tests share an xdist worker
def test_training_on_ray_gives_the_local_weights(ray_head, built_dataset, tmp_path):
    root, _ = built_dataset
    config = TrainConfig(steps=3, batch_size=2, val_every=3, checkpoint_every=3, warmup_steps=1, threads=1, overrides=SMALL)
    local = train(root, tmp_path / "local", config, progress=False)
    remote = train_on_ray(ray_head, root, tmp_path / "ray", config)
    a, b = (load_file(str(tmp_path / d / "model" / "model.safetensors")) for d in ("local", "ray"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert remote["final_train_loss"] == local["final_train_loss"] and remote["final_val_loss"] == local["final_val_loss"]
    assert json.loads((tmp_path / "ray" / "checkpoints" / "last.json").read_text())["dir"] == "step_0000003"
    assert (tmp_path / "ray" / "curve.csv").read_text() == (tmp_path / "local" / "curve.csv").read_text()
    # the CLI path: --ray sends the run to the cluster and writes the usual outputs
    params = tmp_path / "params.yaml"
    params.write_text("train: {threads: 1, perception_batch: 0, checkpoint_every: 2, val_every: 2}\n")
    assert (
        main(
            [
                "train",
                "--policy",
                "gmp",
                "--dataset",
                str(root),
                "--out",
                str(tmp_path / "cli"),
                "--steps",
                "2",
                "--batch-size",
                "2",
                "--set",
                "image_size=64",
                "--ray",
                ray_head,
                "--no-progress",
                "--params",
                str(params),
            ]
        )
        == 0
    )
    assert (tmp_path / "cli" / "model" / "model.safetensors").exists()
