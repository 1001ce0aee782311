"""One process's trials: the controller and one shared renderer, built on its first trial.

Used by local worker processes (`evaluation.evaluate`), by the evaluating process itself with
one worker, and by Ray tasks (`evaluation.ray_trials`): the same code wherever a trial runs, and
each trial seeds torch from its scenario, so rows do not depend on where or in which order it ran.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from evaluation.config import RolloutConfig
from evaluation.rollout import run_trial, scenario_world
from evaluation.scenarios import Scenario
from evaluation.trial_row import TrialRow
from pipeline.sim.config import WorldConfig
from pipeline.sim.render import SharedRenderer
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig

if TYPE_CHECKING:
    from evaluation.controller_spec import ControllerSpec

_WORKER: dict = {}


def init_worker(spec: ControllerSpec, world: WorldConfig, teleop: TeleopConfig, rollout: RolloutConfig, threads: int) -> None:
    """Per-process state; the controller is built on the first trial, so a failure there reaches
    the parent through the result. `threads` bounds torch's threads and the BLAS library's: a
    trial's numpy work (IK, the recogniser) is small systems, which BLAS threads only slow down
    beside other workers (E-061: a trial's CPU 0.32 -> 0.26 s on one BLAS thread, two busy cores)."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(threads)
    threadpool_limits(limits=threads, user_api="blas")
    _WORKER.update(spec=spec, controller=None, renderer=None, world=world, teleop=teleop, rollout=rollout)


def _worker_renderer(scenario: Scenario) -> SharedRenderer:
    """The process's one GL context (made on its first trial; ~0.1 s saved on every later one)."""
    if _WORKER["renderer"] is None:
        world = _WORKER["world"]
        template = ChimeWorld(scenario_world(world, scenario), scenario.scene, scenario.distractors).model
        _WORKER["renderer"] = SharedRenderer(template, world.camera.height, world.camera.width)
    return _WORKER["renderer"]


def release_renderer() -> None:
    """Close this process's shared GL context, if it made one (a later trial makes a new one)."""
    if _WORKER.get("renderer") is not None:
        _WORKER["renderer"].close()
        _WORKER["renderer"] = None


def run_one(scenario: Scenario) -> tuple[TrialRow, np.ndarray]:
    """One trial in this worker (its controller built on the first call): (the row, its audio)."""
    import torch

    if _WORKER["controller"] is None:
        _WORKER["controller"] = _WORKER["spec"].build(_WORKER["teleop"])
    torch.manual_seed(scenario.seed % 2**31)  # stochastic samplers (diffusion) are seeded per trial
    row, audio, _ = run_trial(
        _WORKER["world"], _WORKER["teleop"], scenario, _WORKER["controller"], _WORKER["rollout"], renderer=_worker_renderer(scenario)
    )
    return row, audio
