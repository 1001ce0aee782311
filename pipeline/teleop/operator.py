"""Scripted operator: plays a note plan through the end-effector interface (IK) on both arms.

A strike is pre-strike pose -> constant-speed drive through the contact point -> retreat,
in one of several strike modes with human-like jitter in aim, speed and timing. The idle arm
holds its home pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.music.plan import HANDS, NotePlan
from pipeline.sim.mjcf import ARMS
from pipeline.sim.world import ChimeWorld, N_JOINTS, arm_slice
from pipeline.teleop.clearance import Obstacles
from pipeline.teleop.ik import ArmIK, IKConfig
from pipeline.teleop.modes import STRIKE_MODES, StrikeMode
from pipeline.teleop.trajectory import Keyframe, sample


@dataclass(frozen=True)
class TeleopConfig:
    """Operator behaviour. Times in s, distances in m."""

    horizon_steps: int = 32  # H: control ticks in one demonstration segment
    home_deg: tuple[float, float, float, float, float, float] = (0.0, -20.0, 115.0, 0.0, 50.0, 0.0)
    modes: tuple[str, ...] = tuple(STRIKE_MODES)
    approach_s: tuple[float, float] = (0.35, 0.55)
    min_approach_s: float = 0.2
    standoff_m: float = 0.07  # pre-strike distance of the tip from the contact point
    overshoot_m: float = 0.004  # commanded drive past the contact point
    retreat_s: float = 0.15
    return_s: float = 0.45
    timing_jitter_s: float = 0.015
    aim_jitter_m: float = 0.003
    clearance_m: float = 0.006  # required gap of the tip path from anything but the target
    demo_contact_s: tuple[float, float] = (0.65, 0.9)  # contact time window in a demonstration
    demo_velocity: tuple[float, float] = (0.3, 0.8)
    ik: IKConfig = field(default_factory=IKConfig)

    def __post_init__(self) -> None:
        unknown = [m for m in self.modes if m not in STRIKE_MODES]
        if unknown:
            raise ValueError(f"modes: unknown strike mode(s) {unknown}; expected some of {sorted(STRIKE_MODES)}")


def home_pose(config: TeleopConfig) -> np.ndarray:
    """Both arms' home pose (12,) rad: left j1..j6 then right j1..j6."""
    return np.radians(np.tile(np.asarray(config.home_deg, dtype=np.float64), len(ARMS)))


class InfeasibleStrike(RuntimeError):
    """No strike mode and arm can reach the note cleanly at the requested time."""


@dataclass(frozen=True)
class StrikePlan:
    tube: int
    arm: str
    mode: str
    height_fraction: float
    travel_dir: np.ndarray  # (3,) world unit vector of the tip through the contact
    speed_mps: float
    strike_ticks: int
    standoff_m: float
    q_pre: np.ndarray  # (6,) rad
    q_through: np.ndarray
    q_retreat: np.ndarray


@dataclass
class ScheduledStrike:
    note_index: int
    plan: StrikePlan
    t_pre_s: float
    t_contact_s: float  # planned first-touch time


@dataclass
class Performance:
    commands: np.ndarray  # (T, 12) rad joint targets at the control rate
    strikes: list[ScheduledStrike]


class ScriptedOperator:
    """Plans strikes in `world`'s current scene; create it after `world.reset(home_pose(...))`,
    since it snapshots the obstacles (tubes may be swinging) at construction."""

    def __init__(self, world: ChimeWorld, config: TeleopConfig, rng: np.random.Generator):
        self.world = world
        self.config = config
        self.rng = rng
        self.dt = 1.0 / world.config.physics.control_hz
        self.iks = {arm: ArmIK(world.model, arm, config.ik) for arm in ARMS}
        self.obstacles = Obstacles(world.model, world.data)
        self.tip_radius = world.config.arms.tip_radius_m
        self.home = home_pose(config)
        self.home_arm = {arm: self.home[arm_slice(arm)] for arm in ARMS}
        self._reach_cache: dict[tuple[int, str], bool] = {}

    # ------------------------------------------------------------ geometry
    def _contact_frame(self, tube: int, mode: StrikeMode, height: float, yaw_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tube-axis aim point, horizontal travel direction and handle axis in world coordinates."""
        rot = self.world.rack_rotation()
        yaw = math.radians(yaw_deg)
        travel = rot @ np.array([math.cos(yaw), -math.sin(yaw), 0.0])
        travel[2] = 0.0
        travel /= np.linalg.norm(travel)
        handle = travel + np.array([0.0, 0.0, mode.handle_pitch])
        return self.world.tube_axis_point(tube, height), travel, handle / np.linalg.norm(handle)

    def plan_strike(self, tube: int, arm: str, mode_name: str, velocity: float = 0.5, jitter: bool = True) -> StrikePlan | None:
        """IK-solved strike of `tube` with `arm` in mode `mode_name`, or None if unreachable or blocked."""
        cfg, mode = self.config, STRIKE_MODES[mode_name]
        rng = self.rng if jitter else None

        def noise(scale: float) -> float:
            return float(rng.uniform(-scale, scale)) if rng is not None else 0.0

        height = float(np.clip(mode.height_fraction + noise(mode.height_jitter), 0.15, 0.85))
        aim, travel, handle = self._contact_frame(tube, mode, height, mode.travel_yaw_deg + noise(mode.yaw_jitter_deg))
        aim = aim + np.array([0.0, noise(cfg.aim_jitter_m), noise(cfg.aim_jitter_m)])
        speed = mode.speed_mps * (0.6 + 0.8 * velocity) * (1.0 + noise(mode.speed_jitter))
        reach = self.world.config.rack.material.outer_radius_m + self.tip_radius
        ticks = max(1, round((cfg.standoff_m + cfg.overshoot_m) / (speed * self.dt)))
        standoff = float(np.clip(speed * ticks * self.dt - cfg.overshoot_m, 0.035, 0.12))
        tip_touch = aim - reach * travel
        tip_pre = tip_touch - standoff * travel
        tip_through = tip_touch + cfg.overshoot_m * travel
        tip_retreat = tip_pre - 0.01 * travel + np.array([0.0, 0.0, 0.01])
        ik = self.iks[arm]
        home = self.home_arm[arm]
        pre = ik.solve(tip_pre, handle, home, home)
        through = ik.solve(tip_through, handle, pre.q, home) if pre.converged else None
        retreat = ik.solve(tip_retreat, handle, through.q, home) if through is not None and through.converged else None
        if retreat is None or not retreat.converged:
            return None
        if not (self._path_clear(arm, [home, pre.q], None) and self._path_clear(arm, [pre.q, tip_touch], tube, cartesian=True)):
            return None
        return StrikePlan(tube, arm, mode_name, height, travel, speed, ticks, standoff, pre.q, through.q, retreat.q)

    def _path_clear(self, arm: str, path: list, target: int | None, cartesian: bool = False, samples: int = 24) -> bool:
        """True if the tip sphere keeps `clearance_m` from every obstacle (the target excepted) along
        the joint-space path (or, with `cartesian`, from joints path[0] straight to point path[1])."""
        ik = self.iks[arm]
        if cartesian:
            start, _ = ik.forward(path[0])
            points = [start + u * (path[1] - start) for u in np.linspace(0.0, 1.0, samples)]
        else:
            points = [ik.forward(path[0] + u * (path[1] - path[0]))[0] for u in np.linspace(0.0, 1.0, samples)]
        return all(self.obstacles.clearance(p, self.tip_radius, ignore_tube=target) >= self.config.clearance_m for p in points)

    def reachable(self, tube: int, arm: str) -> bool:
        """Whether `arm` can strike `tube` head-on (front mode, no jitter). Cached per scene."""
        key = (tube, arm)
        if key not in self._reach_cache:
            self._reach_cache[key] = self.plan_strike(tube, arm, "front", jitter=False) is not None
        return self._reach_cache[key]

    def choose_strike(self, tube: int, velocity: float, arms: tuple[str, ...] = ARMS) -> StrikePlan:
        """Draw an arm and strike mode uniformly among the feasible ones (the human's choice):
        the first feasible pair in a random permutation of all (arm, mode) pairs."""
        pairs = [(arm, mode) for arm in arms for mode in self.config.modes]
        for k in self.rng.permutation(len(pairs)):
            arm, mode = pairs[int(k)]
            plan = self.plan_strike(tube, arm, mode, velocity)
            if plan is not None:
                return plan
        raise InfeasibleStrike(f"tube {tube} ({self.world.config.rack.notes[tube]}): no clear strike with arms {list(arms)} and modes {list(self.config.modes)}")

    def _schedule(self, strike: StrikePlan, onset_s: float) -> tuple[float, float]:
        """(pre-strike time on a control tick, planned first-touch time) for contact at `onset_s`."""
        drive = strike.strike_ticks * self.dt
        touch_fraction = strike.standoff_m / (strike.standoff_m + self.config.overshoot_m)
        t_pre = round((onset_s - drive * touch_fraction) / self.dt) * self.dt
        return t_pre, t_pre + drive * touch_fraction

    # ------------------------------------------------------------ performance
    def perform(self, plan: NotePlan, n_steps: int | None = None) -> Performance:
        """Joint targets for the whole plan at the control rate, each note struck at its onset."""
        cfg, dt = self.config, self.dt
        notes = self.world.config.rack.notes
        keyframes = {arm: [Keyframe(0.0, self.home_arm[arm])] for arm in ARMS}
        free_at = {arm: 0.0 for arm in ARMS}
        strikes: list[ScheduledStrike] = []
        order = sorted(range(len(plan.notes)), key=lambda i: plan.onset_s(plan.notes[i]))
        for idx in order:
            note = plan.notes[idx]
            if note.pitch not in notes:
                raise InfeasibleStrike(f"note {note.pitch} is not on this rack {list(notes)}")
            onset = plan.onset_s(note) + float(self.rng.uniform(-cfg.timing_jitter_s, cfg.timing_jitter_s))
            tube = notes.index(note.pitch)
            candidates = (note.hand,) if note.hand else tuple(HANDS)
            scheduled = None
            while candidates and scheduled is None:
                try:
                    strike = self.choose_strike(tube, note.velocity, candidates)
                except InfeasibleStrike:
                    break
                t_pre, t_touch = self._schedule(strike, onset)
                if t_pre - free_at[strike.arm] >= cfg.min_approach_s:
                    scheduled = (strike.arm, strike, t_pre, t_touch)
                else:  # that arm is still busy with the previous note
                    candidates = tuple(a for a in candidates if a != strike.arm)
            if scheduled is None:
                raise InfeasibleStrike(f"note {idx} ({note.pitch} at {onset:.2f} s): no arm is free and able to strike it")
            arm, strike, t_pre, t_touch = scheduled
            approach = min(float(self.rng.uniform(*cfg.approach_s)), t_pre - free_at[arm])
            frames = keyframes[arm]
            if t_pre - approach > frames[-1].t_s:
                frames.append(Keyframe(t_pre - approach, frames[-1].q))
            t_through = t_pre + strike.strike_ticks * dt
            frames += [
                Keyframe(t_pre, strike.q_pre),
                Keyframe(t_through, strike.q_through, "linear"),
                Keyframe(t_through + cfg.retreat_s, strike.q_retreat),
                Keyframe(t_through + cfg.retreat_s + cfg.return_s, self.home_arm[arm]),
            ]
            free_at[arm] = t_through + cfg.retreat_s
            strikes.append(ScheduledStrike(idx, strike, t_pre, t_touch))
        end_s = max(f[-1].t_s for f in keyframes.values())
        total = n_steps if n_steps is not None else int(math.ceil(end_s / dt)) + 1
        times = np.arange(total) * dt
        commands = np.zeros((total, N_JOINTS))
        for arm in ARMS:
            frames = self._trim_overlaps(keyframes[arm])
            commands[:, arm_slice(arm)] = sample(frames, times)
        return Performance(commands, strikes)

    @staticmethod
    def _trim_overlaps(frames: list[Keyframe]) -> list[Keyframe]:
        """Drop return-home keyframes that a later strike's approach overtakes."""
        out: list[Keyframe] = []
        for frame in frames:
            while out and out[-1].t_s >= frame.t_s:
                out.pop()
            out.append(frame)
        return out
