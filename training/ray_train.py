"""One training run as a Ray task (`copolicy train --ray ADDRESS`, params `train.ray_address`).

The task (`train.threads` CPUs, one GPU when `train.device` is cuda) runs `training.trainer.train`
into a temporary directory on its worker and returns the run's results — `model/`,
`metrics.json`, `curve.csv` and the final checkpoint — as one tar archive, which the driver
unpacks into `out` (a temp directory renamed into place). The dataset and perception set are
read at the same paths on the worker (the same machine, or storage every node mounts). On CPU
the weights equal a local run's for the same params and seed (tested on a local head).
"""

from __future__ import annotations

import io
import tarfile
import tempfile
from pathlib import Path

from infra.outputs import atomic_output
from infra.ray_cluster import connect
from training.config import TrainConfig

RESULT_FILES = ("model", "metrics.json", "curve.csv")


def _train_task(dataset: str, config: TrainConfig, perception: str | None) -> tuple[bytes, dict]:
    """(the run's results as a tar archive, the worker's `run_timing`)."""
    from training.trainer import CHECKPOINTS, LAST, train

    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        timing = train(dataset, run, config, progress=False, perception=perception)["timing"]
        buffer = io.BytesIO()
        with tarfile.open(fileobj=buffer, mode="w") as archive:
            for name in RESULT_FILES:
                archive.add(run / name, arcname=name)
            last = run / CHECKPOINTS / LAST
            archive.add(last, arcname=f"{CHECKPOINTS}/{LAST}")
            newest = max((run / CHECKPOINTS).glob("step_*"), key=lambda p: p.name)
            archive.add(newest, arcname=f"{CHECKPOINTS}/{newest.name}")
        return buffer.getvalue(), timing


def train_on_ray(
    address: str, dataset: Path | str, out: Path | str, config: TrainConfig, perception: Path | str | None = None, force: bool = False
) -> dict:
    """Train on the Ray cluster at `address` and unpack the results into `out`; returns the metrics
    with the worker's timing under `timing`, as `training.trainer.train` does."""
    import json

    import ray

    connect(address)
    task = ray.remote(num_cpus=config.threads, num_gpus=1 if config.device == "cuda" else 0)(_train_task)
    archive, timing = ray.get(
        task.remote(str(Path(dataset).resolve()), config, None if perception is None else str(Path(perception).resolve()))
    )
    with (
        atomic_output(out, "train", inputs=[dataset, perception], force=force) as tmp,
        tarfile.open(fileobj=io.BytesIO(archive), mode="r") as tar,
    ):
        tar.extractall(tmp, filter="data")
    return {**json.loads((Path(out) / "metrics.json").read_text()), "timing": timing}
