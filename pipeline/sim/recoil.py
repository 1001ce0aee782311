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
    actuator targets; `reflexes` counts the touches it answered (per arm). `qpos_adr`, `qvel_adr`
    (12,): the arm joints' addresses in `data.qpos` / `data.qvel`."""

    def __init__(self, model: mujoco.MjModel, config: RecoilConfig, qpos_adr: np.ndarray, qvel_adr: np.ndarray):
        self.config = config
        self._touch_adr = {arm: int(model.sensor_adr[model.sensor(f"{arm}_touch").id]) for arm in ARMS}
        self._cols = {arm: slice(i * JOINTS_PER_ARM, (i + 1) * JOINTS_PER_ARM) for i, arm in enumerate(ARMS)}
        self._qpos_adr, self._qvel_adr = qpos_adr, qvel_adr
        self._walls: dict[str, _Wall] = {}
        self.reflexes = dict.fromkeys(ARMS, 0)

    def control(self, command: np.ndarray, data: mujoco.MjData) -> np.ndarray:
        """Actuator targets (12,) rad for joint command `command` (12,) rad, from the touch sensors
        in `data.sensordata` and the measured joint state. Returns `command` itself while no wall
        stands (the hot path: one sensor read per arm and physics sub-step)."""
        if not self.config.enabled:
            return command
        for arm, adr in self._touch_adr.items():
            if arm not in self._walls and data.sensordata[adr] > self.config.trigger_n:
                qdot = data.qvel[self._qvel_adr[self._cols[arm]]]
                speed = float(np.linalg.norm(qdot))
                if speed > self.config.min_speed_rad_s:
                    q = data.qpos[self._qpos_adr[self._cols[arm]]]
                    self._walls[arm] = _Wall(q, qdot / speed, self.config.back_off_s * speed)
                    self.reflexes[arm] += 1
        if not self._walls:
            return command
        ctrl = np.array(command, dtype=np.float64)
        for arm, wall in list(self._walls.items()):
            cols = self._cols[arm]
            ahead = float((command[cols] - wall.q_touch) @ wall.direction) + wall.depth
            if ahead <= 0.0:
                del self._walls[arm]  # the command is back behind the wall: it vanishes
            else:
                ctrl[cols] = command[cols] - ahead * wall.direction
        return ctrl
