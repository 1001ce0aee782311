"""A strike in task space and its rendering into joint targets with the robot's own model.

`StrikeTarget` is what a strike *is*, in the world frame (the robot's base frame): which arm,
where the mallet tip first touches, the direction it travels through the contact, the handle's
pitch and the speed. `StrikeRenderer` turns it into the demonstrations' joint-space segment —
IK for the pre-strike, drive-through and retreat poses, the drive timing for the speed, and the
keyframe trajectory (hold, min-jerk approach, constant-speed drive, retreat, return) — using
only the arms' kinematics (`ArmIK`) and the operator's timing, never the scene. The scripted
operator plans its strikes through it, and so does a policy that predicts a `StrikeTarget`
(action space "strike"): both execute the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.sim.mjcf import ARMS
from pipeline.sim.world import arm_slice
from pipeline.teleop.ik import ArmIK
from pipeline.teleop.trajectory import Keyframe, sample

STRIKE_VECTOR_NAMES = ("arm", "tip_x_m", "tip_y_m", "tip_z_m", "travel_x", "travel_y", "handle_pitch", "speed_mps")
STRIKE_DIM = len(STRIKE_VECTOR_NAMES)
MIN_STANDOFF_M, MAX_STANDOFF_M = 0.035, 0.12
RETREAT_BACK_M, RETREAT_UP_M = 0.01, 0.01


@dataclass(frozen=True)
class StrikeTarget:
    """arm "left"/"right"; tip_touch_m (3,) m: tip centre at first touch; travel_dir (3,) unit,
    horizontal; handle_pitch: rise over run of the handle along the travel; speed_mps: drive speed."""

    arm: str
    tip_touch_m: np.ndarray
    travel_dir: np.ndarray
    handle_pitch: float
    speed_mps: float

    def handle_axis(self) -> np.ndarray:
        """Unit vector (3,) of the mallet handle at contact: the travel direction tilted by the handle pitch."""
        axis = self.travel_dir + np.array([0.0, 0.0, self.handle_pitch])
        return axis / np.linalg.norm(axis)

    def to_vector(self) -> np.ndarray:
        """(8,) float: arm (+1 left, -1 right), tip xyz (m), travel xy (unit), handle pitch, speed (m/s)."""
        arm = 1.0 if self.arm == "left" else -1.0
        return np.array([arm, *self.tip_touch_m, self.travel_dir[0], self.travel_dir[1], self.handle_pitch, self.speed_mps])

    @classmethod
    def from_vector(cls, vector: np.ndarray) -> StrikeTarget:
        """Inverse of `to_vector` for a predicted vector: the arm by sign, travel renormalised,
        speed floored at 0.05 m/s."""
        v = np.asarray(vector, dtype=np.float64)
        if v.shape != (STRIKE_DIM,) or not np.isfinite(v).all():
            raise ValueError(f"strike vector: expected {STRIKE_DIM} finite values {STRIKE_VECTOR_NAMES}, got shape {v.shape}")
        travel = np.array([v[4], v[5], 0.0])
        norm = np.linalg.norm(travel)
        travel = travel / norm if norm > 1e-6 else np.array([1.0, 0.0, 0.0])
        return cls("left" if v[0] >= 0.0 else "right", v[1:4].copy(), travel, float(v[6]), max(float(v[7]), 0.05))


@dataclass(frozen=True)
class SolvedStrike:
    """Joint waypoints (6,) rad of the striking arm and the drive timing."""

    q_pre: np.ndarray
    q_through: np.ndarray
    q_retreat: np.ndarray
    strike_ticks: int  # control ticks of the constant-speed drive from pre-strike to through
    standoff_m: float  # tip distance from the touch point at the pre-strike pose

    def touch_fraction(self, overshoot_m: float) -> float:
        """Fraction of the drive after which the tip reaches the touch point."""
        return self.standoff_m / (self.standoff_m + overshoot_m)


@dataclass(frozen=True)
class StrikeTiming:
    """The operator's timing parameters (s, m), shared by every renderer of its strikes."""

    dt_s: float
    standoff_m: float
    overshoot_m: float
    retreat_s: float
    return_s: float


class StrikeRenderer:
    """Strike targets -> joint waypoints and segments, for both arms of one robot model."""

    def __init__(self, iks: dict[str, ArmIK], home: np.ndarray, timing: StrikeTiming):
        self.iks, self.home, self.timing = iks, np.asarray(home, dtype=np.float64), timing
        self.home_arm = {arm: self.home[arm_slice(arm)] for arm in ARMS}

    def tip_path(self, target: StrikeTarget, standoff_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pre-strike, through, retreat) tip positions (3,) m."""
        t = self.timing
        pre = target.tip_touch_m - standoff_m * target.travel_dir
        through = target.tip_touch_m + t.overshoot_m * target.travel_dir
        retreat = pre - RETREAT_BACK_M * target.travel_dir + np.array([0.0, 0.0, RETREAT_UP_M])
        return pre, through, retreat

    def drive(self, speed_mps: float) -> tuple[int, float]:
        """(drive ticks, standoff m) for a drive at `speed_mps` covering standoff + overshoot."""
        t = self.timing
        ticks = max(1, round((t.standoff_m + t.overshoot_m) / (speed_mps * t.dt_s)))
        standoff = float(np.clip(speed_mps * ticks * t.dt_s - t.overshoot_m, MIN_STANDOFF_M, MAX_STANDOFF_M))
        return ticks, standoff

    def solve(self, target: StrikeTarget, require_convergence: bool = True) -> SolvedStrike | None:
        """IK for the three waypoints (each from the previous, posture = home); None if any fails to
        converge and `require_convergence` (a policy's renderer takes the best effort instead)."""
        ticks, standoff = self.drive(target.speed_mps)
        tips = self.tip_path(target, standoff)
        ik, home, axis = self.iks[target.arm], self.home_arm[target.arm], target.handle_axis()
        q, solved = home, []
        for tip in tips:
            result = ik.solve(tip, axis, q, home)
            if require_convergence and not result.converged:
                return None
            q = result.q
            solved.append(q)
        return SolvedStrike(solved[0], solved[1], solved[2], ticks, standoff)

    def touch_delay_s(self, solved: SolvedStrike) -> float:
        """Time (s) from the pre-strike pose to the tip's first touch."""
        return solved.strike_ticks * self.timing.dt_s * solved.touch_fraction(self.timing.overshoot_m)

    def schedule(self, solved: SolvedStrike, onset_s: float) -> float:
        """Pre-strike time (s, on a control tick) so that the tip touches at `onset_s`."""
        dt = self.timing.dt_s
        return round((onset_s - self.touch_delay_s(solved)) / dt) * dt

    def keyframes(self, arm: str, solved: SolvedStrike, t_pre_s: float, approach_s: float, hold_from: Keyframe) -> list[Keyframe]:
        """Hold `hold_from`, min-jerk approach over `approach_s` to the pre-strike pose at `t_pre_s`,
        linear drive, retreat, return home."""
        t = self.timing
        frames = []
        if t_pre_s - approach_s > hold_from.t_s:
            frames.append(Keyframe(t_pre_s - approach_s, hold_from.q))
        t_through = t_pre_s + solved.strike_ticks * t.dt_s
        return frames + [
            Keyframe(t_pre_s, solved.q_pre),
            Keyframe(t_through, solved.q_through, "linear"),
            Keyframe(t_through + t.retreat_s, solved.q_retreat),
            Keyframe(t_through + t.retreat_s + t.return_s, self.home_arm[arm]),
        ]

    def segment(self, target: StrikeTarget, onset_s: float, approach_s: float, n_steps: int) -> np.ndarray:
        """Joint targets (n_steps, 12) rad of one strike from the home pose, contact at `onset_s`
        (s from the first tick); the idle arm holds home. Best-effort IK (never None)."""
        solved = self.solve(target, require_convergence=False)
        t_pre = self.schedule(solved, onset_s)
        approach = max(min(approach_s, t_pre), self.timing.dt_s)
        times = np.arange(n_steps) * self.timing.dt_s
        commands = np.tile(self.home, (n_steps, 1))
        start = Keyframe(0.0, self.home_arm[target.arm])
        frames = [start] + [f for f in self.keyframes(target.arm, solved, max(t_pre, approach), approach, start) if f.t_s > 0.0]
        commands[:, arm_slice(target.arm)] = sample(frames, times)
        return commands


def travel_direction(rack_rotation: np.ndarray, yaw_deg: float) -> np.ndarray:
    """Horizontal unit travel direction (3,) at `yaw_deg` in the rack frame."""
    yaw = math.radians(yaw_deg)
    travel = rack_rotation @ np.array([math.cos(yaw), -math.sin(yaw), 0.0])
    travel[2] = 0.0
    return travel / np.linalg.norm(travel)
