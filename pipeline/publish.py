"""Publishing the data products: DVC push to a configured remote, and the LeRobot dataset to a
Hugging Face Hub endpoint (public Hub or a self-hosted/mirror endpoint)."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def dvc_push(repo_root: Path | str, targets: list[str] | None = None, remote: str | None = None) -> int:
    """Push pipeline outputs (all of dvc.lock when `targets` is None) to `remote` (the DVC default
    remote when None). Returns the number of files transferred."""
    from dvc.repo import Repo

    with Repo(str(repo_root)) as repo:
        if remote is None and not repo.config["core"].get("remote"):
            raise RuntimeError(f"{repo_root}: no DVC remote configured; add one with `dvc remote add -d NAME URL` or pass --remote")
        return int(repo.push(targets=targets, remote=remote))


def dvc_pull(repo_root: Path | str, targets: list[str] | None = None, remote: str | None = None) -> dict:
    """`dvc pull` of `targets` (all outputs when None) from `remote` (the default when None) into the repository
    at `repo_root`; returns DVC's summary."""
    from dvc.repo import Repo

    with Repo(str(repo_root)) as repo:
        return repo.pull(targets=targets, remote=remote)


def push_dataset_to_hub(root: Path | str, repo_id: str, endpoint: str | None = None, private: bool = False) -> None:
    """Upload the LeRobot dataset at `root` with LeRobot's own `push_to_hub`.

    `endpoint` (e.g. a self-hosted Hub) is passed through HF_ENDPOINT, which huggingface_hub reads
    when it is first imported; authentication uses the usual HF_TOKEN / `huggingface-cli login`.
    """
    if os.environ.get("HF_HUB_OFFLINE", "0").lower() in ("1", "true", "yes"):
        raise RuntimeError("HF_HUB_OFFLINE is set: unset it to push to the Hub (this machine's CI and tests run offline)")
    if endpoint is not None:
        if "huggingface_hub" in sys.modules:
            from huggingface_hub import constants

            if constants.ENDPOINT.rstrip("/") != endpoint.rstrip("/"):
                raise RuntimeError(
                    f"huggingface_hub was imported with endpoint {constants.ENDPOINT}; set HF_ENDPOINT={endpoint} before starting"
                )
        os.environ["HF_ENDPOINT"] = endpoint
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    dataset = LeRobotDataset(repo_id, root=Path(root))
    dataset.push_to_hub(tags=["copolicy", "simulation", "chime"], private=private)
