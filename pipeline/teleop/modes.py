"""Strike modes: the different ways a player strikes the same tube.

Directions are in the rack frame: travel yaw 0 drives the mallet straight into the tube's front
face; positive yaw comes in from the robot's left (+y), negative from its right.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StrikeMode:
    """A way to strike a tube: travel direction through the contact (deg, rack frame), contact
    height, mallet speed (m/s), handle pitch, and the jitter each demonstration draws around them."""

    name: str
    travel_yaw_deg: float  # direction of travel through the contact, rack frame
    height_fraction: float  # contact height along the tube, 0 = top end, 1 = bottom
    speed_mps: float  # commanded mallet speed through the contact at velocity 0.5
    handle_pitch: float  # downward slope of the mallet handle (rise over run, negative = down)
    yaw_jitter_deg: float = 5.0
    height_jitter: float = 0.04
    speed_jitter: float = 0.15  # relative


STRIKE_MODES: dict[str, StrikeMode] = {
    m.name: m
    for m in (
        StrikeMode("front", 0.0, 0.5, 0.75, -0.3),
        StrikeMode("swing_left", 28.0, 0.5, 0.8, -0.2),
        StrikeMode("swing_right", -28.0, 0.5, 0.8, -0.2),
        StrikeMode("high", 0.0, 0.32, 0.85, -0.4),
        StrikeMode("low", 0.0, 0.72, 0.7, 0.1),
        StrikeMode("tap", 0.0, 0.5, 0.32, -0.3, speed_jitter=0.1),
    )
}
