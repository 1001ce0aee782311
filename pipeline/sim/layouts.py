"""Rack layouts: which tubes hang on the crossbar, and how far apart.

A `RackLayout` is the part of the instrument that varies between scenes when layout
randomisation is on (`world.layouts.enabled`): the notes (so the tube count and, by the bar law,
the tube lengths) and the spacing (m). A scene that carries a layout is played on it; a scene
without one is played on `world.rack`. Tube slot i is always the i-th tube present, lowest pitch
first (robot's left), so a note plan's `target.tube<i>` and c's `tube<i>.present` keep their
meaning for every tube count and LeRobot's feature schema stays fixed at `MAX_TUBES` slots.

Training layouts are contiguous runs of `pitch_pool` (experiment E-050, docs/experiments.md):
a tube count from `tube_counts`, a first pitch uniform among the runs that fit, a spacing uniform
in `spacing_m`. The generalisation suite's held-out families lie outside this set by
construction (a count and a gapped pitch set never drawn; a spacing beyond the range).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pipeline.sim.config import LayoutConfig, RackConfig, WorldConfig


@dataclass(frozen=True)
class RackLayout:
    """notes: ascending pitches, one tube each (2..MAX_TUBES); spacing_m: tube axis to tube axis (m)."""

    notes: tuple[str, ...]
    spacing_m: float

    def __post_init__(self) -> None:
        # RackConfig's checks (tube count, ascending pitches, room between tubes) with this layout's values
        RackConfig(notes=tuple(self.notes), spacing_m=float(self.spacing_m))

    def to_dict(self) -> dict:
        """The layout as JSON values."""
        return {"notes": list(self.notes), "spacing_m": float(self.spacing_m)}

    @classmethod
    def from_dict(cls, data: dict) -> RackLayout:
        """The layout `to_dict` wrote."""
        return cls(tuple(data["notes"]), float(data["spacing_m"]))

    def applied_to(self, rack: RackConfig) -> RackConfig:
        """`rack` with this layout's notes and spacing."""
        return dataclasses.replace(rack, notes=tuple(self.notes), spacing_m=float(self.spacing_m))


def layout_in(config: LayoutConfig, layout: RackLayout) -> bool:
    """True if `sample_layout(config, ...)` can draw `layout` (how a suite proves a family held out)."""
    n = len(layout.notes)
    if n not in config.tube_counts or not config.spacing_m[0] <= layout.spacing_m <= config.spacing_m[1]:
        return False
    pool = list(config.pitch_pool)
    return layout.notes[0] in pool and tuple(pool[pool.index(layout.notes[0]) :][:n]) == tuple(layout.notes)


def sample_layout(config: LayoutConfig, rng: np.random.Generator) -> RackLayout:
    """One training layout: three draws from `rng`, in a fixed order (count, first pitch, spacing)."""
    n = int(rng.choice(config.tube_counts))
    first = int(rng.integers(0, len(config.pitch_pool) - n + 1))
    spacing = float(rng.uniform(*config.spacing_m))
    return RackLayout(tuple(config.pitch_pool[first : first + n]), spacing)


def world_for_layout(world: WorldConfig, layout: RackLayout | None) -> WorldConfig:
    """`world` with its rack replaced by `layout` (unchanged for None)."""
    if layout is None:
        return world
    return dataclasses.replace(world, rack=layout.applied_to(world.rack))
