"""The arm controller's strike reflex (`RecoilConfig`): back off from a touch, follow the command
again once it has itself come back.

A touch of the mallet head while the arm moves puts a wall in joint space, `back_off_s` of the
arm's own motion behind the pose of the touch, perpendicular to that motion: the actuators get the
command with any part of it beyond the wall removed (so the arm recoils at once, and still follows
the command's motion along the wall), and the wall vanishes when the command is behind it. The
actuator targets stay continuous throughout (no jump at release).

Runs inside `ChimeWorld.step`, on every physics sub-step, between the interpolated joint command
and the position actuators. It reads only the robot's own sensors — the mallet heads' touch
sensors and the arm's joint positions and velocities — so the expert and every policy execute
through it alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pipeline.sim.config import RecoilConfig
from pipeline.sim.mjcf import ARMS, JOINTS_PER_ARM


@dataclass
class _Wall:
    """A joint-space half-space the arm's command is clamped behind: points q with
    (q - q_touch) . direction <= -depth."""

    q_touch: np.ndarray  # (6,) rad: the arm's pose at the touch
    direction: np.ndarray  # (6,) unit: joint-space direction of its motion at the touch
    depth: float  # rad: the wall stands this far behind the touch pose along `direction`


class StrikeRecoil:
    """Per-arm reflex state for one episode. `control` maps a (12,) rad command to the (12,) rad
    actuator targets; `reflexes` counts the touches it answered (per arm)."""

    def __init__(self, model: mujoco.MjModel, config: RecoilConfig):
        self.config = config
        self._touch_adr = {arm: int(model.sensor_adr[model.sensor(f"{arm}_touch").id]) for arm in ARMS}
        self._walls: dict[str, _Wall] = {}
        self.reflexes = {arm: 0 for arm in ARMS}

    def control(self, command: np.ndarray, data: mujoco.MjData, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Actuator targets (12,) rad for joint command `command` (12,) rad, given the measured joint
        positions `q` and velocities `qdot` (12,) and the touch sensors in `data.sensordata`."""
        if not self.config.enabled:
            return command
        ctrl = np.array(command, dtype=np.float64)
        for index, arm in enumerate(ARMS):
            cols = slice(index * JOINTS_PER_ARM, (index + 1) * JOINTS_PER_ARM)
            wall = self._walls.get(arm)
            if wall is None:
                speed = float(np.linalg.norm(qdot[cols]))
                if data.sensordata[self._touch_adr[arm]] <= self.config.trigger_n or speed <= self.config.min_speed_rad_s:
                    continue
                wall = _Wall(q[cols].copy(), qdot[cols] / speed, self.config.back_off_s * speed)
                self._walls[arm] = wall
                self.reflexes[arm] += 1
            ahead = float((command[cols] - wall.q_touch) @ wall.direction) + wall.depth
            if ahead <= 0.0:
                del self._walls[arm]  # the command is back behind the wall: it vanishes
                continue
            ctrl[cols] = command[cols] - ahead * wall.direction
        return ctrl
