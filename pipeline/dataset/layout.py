"""Feature layout of the copolicy LeRobot dataset.

`observation.environment_state` (float32, ENV_STATE_DIM = 53) carries the note plan N^r and the
constraints c, so every policy (LeRobot's own included) is conditioned on the same inputs:
  [0:8]   target.tube<i>    one-hot of the tube to strike (slot = tube index, low to high pitch)
  [8]     target.velocity   dynamic in [0, 1] (0.5 = mezzo)
  [9]     target.onset_in_s seconds from this frame to the planned contact (negative after it)
  [10:53] c                 the constraint vector, layout in `pipeline.sim.constraints`

`action.strike` (float32, 8, the same on every frame of an episode) is the demonstrated strike in
task space (`pipeline.teleop.strike.STRIKE_VECTOR_NAMES`): the target of policies whose action
space is "strike"; `action` stays the joint targets every policy is evaluated by.
"""

from __future__ import annotations

import numpy as np

from pipeline.sim.config import MAX_TUBES
from pipeline.sim.constraints import CONSTRAINT_DIM, constraint_names
from pipeline.sim.world import JOINT_NAMES
from pipeline.teleop.strike import STRIKE_VECTOR_NAMES

IMAGE_KEY = "observation.images.ego"
STATE_KEY = "observation.state"
ACTION_KEY = "action"
ENV_KEY = "observation.environment_state"
STRIKE_KEY = "action.strike"
PLAN_DIM = MAX_TUBES + 2
ONSET_INDEX = MAX_TUBES + 1  # target.onset_in_s
ENV_STATE_DIM = PLAN_DIM + CONSTRAINT_DIM
FPS_KEY = "control_hz"


def env_state_names() -> list[str]:
    """Names of the `observation.environment_state` entries, in order: target one-hot, velocity, onset, then c."""
    return [f"target.tube{i}" for i in range(MAX_TUBES)] + ["target.velocity", "target.onset_in_s"] + [f"c.{n}" for n in constraint_names()]


def features(height: int, width: int) -> dict:
    """LeRobot feature spec (shapes per frame)."""
    joints = list(JOINT_NAMES)
    return {
        IMAGE_KEY: {"dtype": "video", "shape": (height, width, 3), "names": ["height", "width", "channels"]},
        STATE_KEY: {"dtype": "float32", "shape": (len(joints),), "names": joints},
        ACTION_KEY: {"dtype": "float32", "shape": (len(joints),), "names": joints},
        ENV_KEY: {"dtype": "float32", "shape": (ENV_STATE_DIM,), "names": env_state_names()},
        STRIKE_KEY: {"dtype": "float32", "shape": (len(STRIKE_VECTOR_NAMES),), "names": list(STRIKE_VECTOR_NAMES)},
    }


def environment_state(target_tube: int, velocity: float, onset_s: float, constraints: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """Env-state rows (T, 53) for frames at times `t_s` (s) of one single-note demonstration."""
    t_s = np.asarray(t_s, dtype=np.float64)
    rows = np.zeros((len(t_s), ENV_STATE_DIM), dtype=np.float32)
    rows[:, target_tube] = 1.0
    rows[:, MAX_TUBES] = velocity
    rows[:, ONSET_INDEX] = onset_s - t_s
    rows[:, PLAN_DIM:] = np.asarray(constraints, dtype=np.float32)
    return rows


def task_string(note: str, arm: str) -> str:
    """Natural-language task, e.g. 'strike E4 with the right arm'."""
    return f"strike {note} with the {arm} arm"
