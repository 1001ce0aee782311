"""Teleoperation and IK settings (`params.yaml` sections `teleop`, `teleop.ik`): plain dataclasses, no simulation code."""

from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.teleop.modes import STRIKE_MODES


@dataclass(frozen=True)
class IKConfig:
    """Damped-least-squares IK of one arm's mallet tip (`pipeline.teleop.ik.ArmIK`): tolerances in m, degrees and rad."""

    damping: float = 0.02  # DLS lambda
    axis_weight: float = 0.25  # weight of the handle-axis error relative to metres of position error
    posture_weight: float = 0.2  # gain of the null-space pull towards the posture
    max_iters: int = 120
    position_tol_m: float = 5e-4
    axis_tol_deg: float = 4.0
    max_step_rad: float = 0.25


@dataclass(frozen=True)
class TeleopConfig:
    """Operator behaviour. Times in s, distances in m."""

    horizon_steps: int = 32  # H: control ticks in one demonstration segment
    home_deg: tuple[float, float, float, float, float, float] = (0.0, -20.0, 115.0, 0.0, 50.0, 0.0)
    modes: tuple[str, ...] = tuple(STRIKE_MODES)
    approach_s: tuple[float, float] = (0.45, 0.45)  # approach duration drawn uniformly in this range
    min_approach_s: float = 0.2
    standoff_m: float = 0.07  # pre-strike distance of the tip from the contact point
    overshoot_m: float = 0.025  # commanded drive past the planned contact point: a tube up to this much farther is still
    # struck at full speed; a nearer one is met early and the arms' strike reflex (world.arms.recoil) rebounds from it (E-032)
    retreat_s: float = 0.15
    return_s: float = 0.45
    strike_jitter: float = 0.0  # scale of the per-strike jitter below and of each mode's yaw/height/speed jitter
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
        if self.strike_jitter < 0:
            raise ValueError(f"strike_jitter must be >= 0, got {self.strike_jitter}")
        if not 0 < self.approach_s[0] <= self.approach_s[1]:
            raise ValueError(f"approach_s must be (low, high) with 0 < low <= high, got {self.approach_s}")
