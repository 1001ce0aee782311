"""Scripted operator: plays a note plan through the end-effector interface (IK) on both arms.

A strike is pre-strike pose -> constant-speed drive through the contact point -> retreat,
in one of several strike modes, optionally with human-like jitter in aim, speed and timing
(`strike_jitter` scales it; 0 = consistent demonstrations: one strike per scene, tube, arm and
mode). The strike is planned in task space from the scene (`StrikeTarget`) and rendered to joints
by `StrikeRenderer` with the robot's own kinematics. The idle arm holds its home pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.music.plan import HANDS, NotePlan
from pipeline.sim.mjcf import ARMS
from pipeline.sim.world import N_JOINTS, ChimeWorld, arm_slice
from pipeline.teleop.clearance import Obstacles
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.ik import ArmIK
from pipeline.teleop.modes import STRIKE_MODES, StrikeMode
from pipeline.teleop.strike import SolvedStrike, StrikeRenderer, StrikeTarget, StrikeTiming, travel_direction
from pipeline.teleop.trajectory import Keyframe, sample


def home_pose(config: TeleopConfig) -> np.ndarray:
    """Both arms' home pose (12,) rad: left j1..j6 then right j1..j6."""
    return np.radians(np.tile(np.asarray(config.home_deg, dtype=np.float64), len(ARMS)))


class InfeasibleStrike(RuntimeError):
    """No strike mode and arm can reach the note cleanly at the requested time."""


def strike_timing(config: TeleopConfig, control_hz: float) -> StrikeTiming:
    """The timing of a rendered strike (tick length, standoff, overshoot, retreat and return) for `config` at
    `control_hz`."""
    return StrikeTiming(1.0 / control_hz, config.standoff_m, config.overshoot_m, config.retreat_s, config.return_s)


@dataclass(frozen=True)
class StrikePlan:
    """How one note is struck: tube, strike mode, contact height and the task-space strike target."""

    tube: int
    mode: str
    height_fraction: float
    target: StrikeTarget  # the strike in task space (arm, touch point, travel, handle pitch, speed)
    solved: SolvedStrike  # its joint waypoints and drive timing

    @property
    def arm(self) -> str:
        """The arm that strikes."""
        return self.target.arm


@dataclass
class ScheduledStrike:
    """A strike placed in time: its note, plan, the start of its approach and the planned first touch (s)."""

    note_index: int
    plan: StrikePlan
    t_pre_s: float
    t_contact_s: float  # planned first-touch time


@dataclass
class Performance:
    """A performed plan: joint targets (T, 12) rad at the control rate and the strikes scheduled in it."""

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
        self.renderer = StrikeRenderer(self.iks, self.home, strike_timing(config, world.config.physics.control_hz))
        self._reach_cache: dict[tuple[int, str], bool] = {}

    # ------------------------------------------------------------ geometry
    def strike_target(self, tube: int, arm: str, mode: StrikeMode, velocity: float, noise) -> tuple[StrikeTarget, float]:
        """(task-space strike of `tube` from the scene's ground truth, contact height fraction);
        `noise(scale)` draws one jitter value."""
        cfg = self.config
        height = float(np.clip(mode.height_fraction + noise(mode.height_jitter), 0.15, 0.85))
        travel = travel_direction(self.world.rack_rotation(), mode.travel_yaw_deg + noise(mode.yaw_jitter_deg))
        aim = self.world.tube_axis_point(tube, height) + np.array([0.0, noise(cfg.aim_jitter_m), noise(cfg.aim_jitter_m)])
        speed = mode.speed_mps * (0.6 + 0.8 * velocity) * (1.0 + noise(mode.speed_jitter))
        reach = self.world.config.rack.material.outer_radius_m + self.tip_radius
        return StrikeTarget(arm, aim - reach * travel, travel, mode.handle_pitch, float(speed)), height

    def plan_strike(self, tube: int, arm: str, mode_name: str, velocity: float = 0.5, jitter: bool = True) -> StrikePlan | None:
        """IK-solved strike of `tube` with `arm` in mode `mode_name`, or None if unreachable or blocked."""
        scale = self.config.strike_jitter if jitter else 0.0

        def noise(width: float) -> float:
            return float(self.rng.uniform(-width * scale, width * scale)) if scale > 0 else 0.0

        target, height = self.strike_target(tube, arm, STRIKE_MODES[mode_name], velocity, noise)
        solved = self.renderer.solve(target)
        if solved is None:
            return None
        home = self.home_arm[arm]
        if not (
            self._path_clear(arm, [home, solved.q_pre], None)
            and self._path_clear(arm, [solved.q_pre, target.tip_touch_m], tube, cartesian=True)
        ):
            return None
        return StrikePlan(tube, mode_name, height, target, solved)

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
        raise InfeasibleStrike(
            f"tube {tube} ({self.world.config.rack.notes[tube]}): no clear strike with arms {list(arms)} and modes {list(self.config.modes)}"
        )

    def _schedule(self, strike: StrikePlan, onset_s: float) -> tuple[float, float]:
        """(pre-strike time on a control tick, planned first-touch time) for contact at `onset_s`."""
        t_pre = self.renderer.schedule(strike.solved, onset_s)
        return t_pre, t_pre + self.renderer.touch_delay_s(strike.solved)

    # ------------------------------------------------------------ performance
    def perform(self, plan: NotePlan, n_steps: int | None = None) -> Performance:
        """Joint targets for the whole plan at the control rate, each note struck at its onset."""
        cfg, dt = self.config, self.dt
        notes = self.world.config.rack.notes
        keyframes = {arm: [Keyframe(0.0, self.home_arm[arm])] for arm in ARMS}
        free_at = dict.fromkeys(ARMS, 0.0)
        strikes: list[ScheduledStrike] = []
        order = sorted(range(len(plan.notes)), key=lambda i: plan.onset_s(plan.notes[i]))
        for idx in order:
            note = plan.notes[idx]
            if note.pitch not in notes:
                raise InfeasibleStrike(f"note {note.pitch} is not on this rack {list(notes)}")
            jitter = cfg.timing_jitter_s * cfg.strike_jitter
            onset = plan.onset_s(note) + (float(self.rng.uniform(-jitter, jitter)) if jitter > 0 else 0.0)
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
            low, high = cfg.approach_s
            approach = min(float(self.rng.uniform(low, high)) if high > low else low, t_pre - free_at[arm])
            keyframes[arm] += self.renderer.keyframes(arm, strike.solved, t_pre, approach, keyframes[arm][-1])
            free_at[arm] = t_pre + strike.solved.strike_ticks * dt + cfg.retreat_s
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
