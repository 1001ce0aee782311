"""Which of the demonstrations' six strike modes a contact realised, from the measured contact:
travel yaw in the rack frame, contact height along the tube and approach speed.

Rules, in order: height < 0.41 -> high, height > 0.61 -> low (the modes aim at 0.32 / 0.5 /
0.72 of the length); yaw > 15 deg -> swing_left, yaw < -15 deg -> swing_right (aims +-28 deg);
approach speed < 0.55 m/s -> tap, else front. The speed threshold lies between the measured
expert approach speeds of tap (0.26-0.43 m/s) and front (0.73-0.80 m/s) strikes at velocities
0.3-0.8, driven through the arms' strike reflex (E-032; before it, 0.35 and 0.52 m/s).
"""

from __future__ import annotations

import math

import numpy as np

HIGH_BELOW, LOW_ABOVE, SWING_YAW_DEG, TAP_BELOW_MPS = 0.41, 0.61, 15.0, 0.55


def travel_yaw_deg(travel_world: np.ndarray, rack_rotation: np.ndarray) -> float:
    """Yaw (deg) of a world travel direction in the rack frame: 0 = straight into the front face,
    positive = coming in from the robot's left (+y), as `pipeline.teleop.modes` defines it."""
    local = rack_rotation.T @ np.asarray(travel_world, dtype=np.float64)
    return math.degrees(math.atan2(-local[1], local[0]))  # the operator drives along (cos yaw, -sin yaw)


def classify_mode(yaw_deg: float, height_fraction: float, speed_mps: float) -> str:
    """The realised strike mode of a contact from its travel yaw (deg), contact height (fraction from the top)
    and approach speed (m/s), by the module's rules."""
    if height_fraction < HIGH_BELOW:
        return "high"
    if height_fraction > LOW_ABOVE:
        return "low"
    if yaw_deg > SWING_YAW_DEG:
        return "swing_left"
    if yaw_deg < -SWING_YAW_DEG:
        return "swing_right"
    return "tap" if speed_mps < TAP_BELOW_MPS else "front"
