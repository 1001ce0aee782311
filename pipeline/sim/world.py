"""`ChimeWorld`: one episode's MuJoCo model, stepped at the control rate.

Commands are joint-position targets for both arms, q: (12,) rad, ordered left j1..j6 then
right j1..j6. Between two control ticks the target is linearly interpolated over the physics
sub-steps (first-order hold), as a real joint-trajectory controller does, and passes through the
arms' strike reflex (`StrikeRecoil`) on its way to the position actuators.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from pipeline.sim.config import WorldConfig
from pipeline.sim.contacts import ContactEvent, ContactMonitor
from pipeline.sim.distractors import Distractor
from pipeline.sim.layouts import world_for_layout
from pipeline.sim.mjcf import ARMS, JOINTS_PER_ARM, build_mjcf
from pipeline.sim.recoil import StrikeRecoil
from pipeline.sim.render import SharedRenderer
from pipeline.sim.scene import Scene, tube_frequencies_hz, tube_lengths_m

N_JOINTS = len(ARMS) * JOINTS_PER_ARM
JOINT_NAMES = tuple(f"{arm}_j{j + 1}" for arm in ARMS for j in range(JOINTS_PER_ARM))
GRAVITY = 9.81


def arm_slice(arm: str) -> slice:
    """Columns of a (…, 12) joint array that belong to `arm`."""
    start = ARMS.index(arm) * JOINTS_PER_ARM
    return slice(start, start + JOINTS_PER_ARM)


class ChimeWorld:
    """Simulator for one scene. Use as a context manager so the renderer is released.

    `renderer`: a `SharedRenderer` to draw frames with (it outlives the world; many worlds share
    it); without one the world makes its own on the first `render`. A scene with a rack layout is
    played on it: `self.config` is `config` with that layout's notes and spacing."""

    def __init__(self, config: WorldConfig, scene: Scene, distractors: tuple[Distractor, ...] = (), renderer: SharedRenderer | None = None):
        config = world_for_layout(config, scene.layout)
        self.config = config
        self.scene = scene
        self.distractors = distractors
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(config, scene, distractors))
        self.data = mujoco.MjData(self.model)
        self.tube_lengths_m = tube_lengths_m(config.rack, scene)
        self.tube_frequencies_hz = tube_frequencies_hz(config.rack, scene)
        self.n_tubes = len(config.rack.notes)
        joint_ids = [self.model.joint(name).id for name in JOINT_NAMES]
        self._qpos_adr = np.array([self.model.jnt_qposadr[j] for j in joint_ids])
        self._qvel_adr = np.array([self.model.jnt_dofadr[j] for j in joint_ids])
        self.joint_limits = self.model.jnt_range[joint_ids].copy()  # (12, 2) rad
        self._tube_qpos = [self.model.jnt_qposadr[self.model.joint(f"tube{i}_ball").id] for i in range(self.n_tubes)]
        self._tube_qvel = [self.model.jnt_dofadr[self.model.joint(f"tube{i}_ball").id] for i in range(self.n_tubes)]
        self._tube_geom = [self.model.geom(f"tube{i}").id for i in range(self.n_tubes)]
        self._tube_body = [self.model.body(f"tube{i}").id for i in range(self.n_tubes)]
        self.monitor = ContactMonitor(self.model, config.contacts, self.tube_lengths_m)
        self.recoil = StrikeRecoil(self.model, config.arms.recoil, self._qpos_adr, self._qvel_adr)
        self._command = np.zeros(N_JOINTS)
        self._renderer: mujoco.Renderer | None = None
        self._shared_renderer = renderer

    # ----------------------------------------------------------------- lifecycle
    def __enter__(self) -> ChimeWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Release the world's renderer (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def reset(self, q_arms: np.ndarray) -> None:
        """Put both arms at `q_arms` (12,) rad, at rest, and start the scene's residual swings."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qpos_adr] = q_arms
        self.data.ctrl[:] = q_arms
        self._command = np.array(q_arms, dtype=np.float64)
        for vib in self.scene.vibrating:
            self._start_swing(vib.tube, vib.amplitude_deg, vib.azimuth_deg, vib.phase_rad)
        mujoco.mj_forward(self.model, self.data)
        self.monitor = ContactMonitor(self.model, self.config.contacts, self.tube_lengths_m)
        self.recoil = StrikeRecoil(self.model, self.config.arms.recoil, self._qpos_adr, self._qvel_adr)

    def _start_swing(self, tube: int, amplitude_deg: float, azimuth_deg: float, phase_rad: float) -> None:
        """Pendulum state of a rod pivoting at its top: theta = A sin(w t + phase), w = sqrt(3 g / 2 L)."""
        omega = math.sqrt(3.0 * GRAVITY / (2.0 * self.tube_lengths_m[tube]))
        amp = math.radians(amplitude_deg)
        theta, theta_dot = amp * math.sin(phase_rad), amp * omega * math.cos(phase_rad)
        az = math.radians(azimuth_deg)
        axis = np.array([-math.sin(az), math.cos(az), 0.0])
        adr = self._tube_qpos[tube]
        self.data.qpos[adr : adr + 4] = [math.cos(theta / 2), *(math.sin(theta / 2) * axis)]
        dadr = self._tube_qvel[tube]
        self.data.qvel[dadr : dadr + 3] = theta_dot * axis

    # ----------------------------------------------------------------- stepping
    def step(self, q_target: np.ndarray) -> None:
        """Advance one control tick towards joint targets `q_target` (12,) rad."""
        q_target = np.clip(np.asarray(q_target, dtype=np.float64), self.joint_limits[:, 0], self.joint_limits[:, 1])
        start = self._command
        n = self.config.physics.substeps
        for k in range(1, n + 1):
            command = start + (q_target - start) * (k / n)
            self.data.ctrl[:] = self.recoil.control(command, self.data)
            mujoco.mj_step(self.model, self.data)
            self.monitor.step(self.data)
        self._command = q_target

    def events(self) -> list[ContactEvent]:
        """Close open contacts and return all events so far."""
        return self.monitor.finish()

    # ----------------------------------------------------------------- state
    def joint_positions(self) -> np.ndarray:
        """Measured joint positions (12,) rad."""
        return self.data.qpos[self._qpos_adr].copy()

    def joint_velocities(self) -> np.ndarray:
        """Measured joint velocities (12,) rad/s."""
        return self.data.qvel[self._qvel_adr].copy()

    def tube_swing_deg(self) -> np.ndarray:
        """Current tilt of each tube from vertical (deg). Shape (N,)."""
        out = np.empty(self.n_tubes)
        for i, adr in enumerate(self._tube_qpos):
            w = float(np.clip(abs(self.data.qpos[adr]), 0.0, 1.0))
            out[i] = math.degrees(2.0 * math.acos(w))
        return out

    def tube_axis_point(self, tube: int, fraction: float) -> np.ndarray:
        """World position (m) on tube `tube`'s axis at `fraction` of its length (0 = top end)."""
        centre = self.data.geom_xpos[self._tube_geom[tube]]
        axis = self.data.geom_xmat[self._tube_geom[tube]].reshape(3, 3)[:, 2]
        return centre + axis * (0.5 - fraction) * self.tube_lengths_m[tube]

    def rack_rotation(self) -> np.ndarray:
        """Rack frame rotation (3, 3): column 0 points from the robot side through the rack (x)."""
        return self.data.xmat[self.model.body("rack").id].reshape(3, 3).copy()

    # ----------------------------------------------------------------- rendering
    def render(self, camera: str = "ego") -> np.ndarray:
        """RGB frame from `camera`: (H, W, 3) uint8."""
        if self._shared_renderer is not None:
            return self._shared_renderer.render(self.model, self.data, camera)
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.config.camera.height, self.config.camera.width)
        self._renderer.update_scene(self.data, camera)
        return self._renderer.render().copy()
