"""Connecting this process to a Ray cluster (`--ray ADDRESS`; evaluation trials and training runs)."""

from __future__ import annotations

import os


def connect(address: str) -> None:
    """Join the cluster at `address` once per process; its workers render headless like local
    ones (`MUJOCO_GL` from this process, egl by default), whatever the head's environment."""
    import ray

    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False, runtime_env={"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}})
