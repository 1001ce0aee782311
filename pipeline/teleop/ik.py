"""Damped-least-squares inverse kinematics for one arm's mallet tip (position + handle axis)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pipeline.sim.mjcf import JOINTS_PER_ARM
from pipeline.teleop.config import IKConfig


@dataclass(frozen=True)
class IKResult:
    """A damped-least-squares IK solution: joint angles (6,) rad, position error (m), tool-axis error (deg),
    whether it converged."""

    q: np.ndarray  # (6,) rad
    position_error_m: float
    axis_error_deg: float
    converged: bool


class ArmIK:
    """IK on a private `MjData`, so solving never disturbs the running simulation."""

    def __init__(self, model: mujoco.MjModel, arm: str, config: IKConfig = IKConfig()):
        self.model = model
        self.config = config
        self.data = mujoco.MjData(model)
        joint_ids = [model.joint(f"{arm}_j{j + 1}").id for j in range(JOINTS_PER_ARM)]
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self.limits = model.jnt_range[joint_ids].copy()
        self.site_id = model.site(f"{arm}_tip").id
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tip position (3,) m and handle axis (3,) unit vector for arm joints `q` (6,) rad."""
        self.data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site_id].copy(), self.data.site_xmat[self.site_id].reshape(3, 3)[:, 2].copy()

    def solve(self, target_pos: np.ndarray, target_axis: np.ndarray, q_init: np.ndarray, q_posture: np.ndarray) -> IKResult:
        """Joints that put the tip at `target_pos` (m) with the handle along `target_axis`."""
        cfg = self.config
        target_axis = np.asarray(target_axis, dtype=np.float64) / np.linalg.norm(target_axis)
        q = np.clip(np.array(q_init, dtype=np.float64), self.limits[:, 0], self.limits[:, 1])
        w = cfg.axis_weight
        eye = np.eye(JOINTS_PER_ARM)
        for _ in range(cfg.max_iters):
            pos, axis = self.forward(q)
            e_pos = target_pos - pos
            e_axis = np.cross(axis, target_axis)
            axis_err = np.degrees(np.arccos(np.clip(np.dot(axis, target_axis), -1.0, 1.0)))
            if np.linalg.norm(e_pos) < cfg.position_tol_m and axis_err < cfg.axis_tol_deg:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site_id)
            jac = np.vstack([self._jacp[:, self.dof_adr], w * self._jacr[:, self.dof_adr]])
            err = np.concatenate([e_pos, w * e_axis])
            jac_pinv = jac.T @ np.linalg.inv(jac @ jac.T + cfg.damping**2 * np.eye(len(err)))
            null = eye - jac_pinv @ jac
            dq = jac_pinv @ err + null @ (cfg.posture_weight * (q_posture - q))
            scale = max(1.0, np.abs(dq).max() / cfg.max_step_rad)
            q = np.clip(q + dq / scale, self.limits[:, 0], self.limits[:, 1])
        pos, axis = self.forward(q)
        pos_err = float(np.linalg.norm(target_pos - pos))
        axis_err = float(np.degrees(np.arccos(np.clip(np.dot(axis, target_axis), -1.0, 1.0))))
        converged = pos_err < 2 * cfg.position_tol_m and axis_err < 2 * cfg.axis_tol_deg
        return IKResult(q, pos_err, axis_err, converged)
