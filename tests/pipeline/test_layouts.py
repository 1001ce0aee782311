"""Rack layouts drawn per scene (pipeline/sim/layouts.py): draws, held-out tests, worlds, records."""

import dataclasses

import numpy as np
import pytest

from pipeline.sim.config import LayoutConfig, WorldConfig
from pipeline.sim.layouts import RackLayout, layout_in, sample_layout, world_for_layout
from pipeline.sim.mjcf import tube_y_positions
from pipeline.sim.scene import Scene, sample_scene, tube_lengths_m
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import home_pose

TRAINING = LayoutConfig(enabled=True)
PENTATONIC = RackLayout(("C4", "D4", "E4", "G4", "A4"), 0.065)
WIDE = RackLayout(("C4", "D4", "E4", "F4", "G4", "A4"), 0.085)


def test_draws_are_deterministic_contiguous_runs_within_the_configured_ranges():
    draws = [sample_layout(TRAINING, np.random.default_rng(i)) for i in range(200)]
    assert draws == [sample_layout(TRAINING, np.random.default_rng(i)) for i in range(200)]
    pool = list(TRAINING.pitch_pool)
    for layout in draws:
        n = len(layout.notes)
        assert n in TRAINING.tube_counts and 0.055 <= layout.spacing_m <= 0.075
        start = pool.index(layout.notes[0])
        assert list(layout.notes) == pool[start : start + n] and layout_in(TRAINING, layout)
    assert {len(d.notes) for d in draws} == set(TRAINING.tube_counts)  # every count occurs in 200 draws


def test_the_suites_held_out_families_cannot_be_drawn():
    assert not layout_in(TRAINING, PENTATONIC)  # a count (5) and a gapped pitch set never drawn
    assert not layout_in(TRAINING, WIDE)  # a spacing beyond the range
    assert layout_in(TRAINING, RackLayout(WorldConfig().rack.notes, 0.065))  # the paper's rack is a training layout


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"tube_counts": (1,)}, "tube_counts"),
        ({"tube_counts": (9,)}, "tube_counts"),
        ({"tube_counts": (2,), "pitch_pool": ("D4", "C4", "E4", "F4")}, "pitch_pool"),
        ({"spacing_m": (0.07, 0.05)}, "spacing_m"),
        ({"spacing_m": (0.01, 0.05)}, "no gap"),
    ],
)
def test_bad_layout_configs_name_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        LayoutConfig(**fields)


def test_a_layout_without_room_between_tubes_is_refused():
    with pytest.raises(ValueError, match="no gap"):
        RackLayout(("C4", "D4"), 0.01)


def test_layouts_off_draws_exactly_the_scene_it_drew_before():
    world = WorldConfig()
    plain = sample_scene(world.rack, world.randomization, 6.0, np.random.default_rng(3))
    off = sample_scene(world.rack, world.randomization, 6.0, np.random.default_rng(3), LayoutConfig(enabled=False))
    assert plain == off and plain.layout is None


def test_a_scene_with_a_layout_round_trips_and_old_records_read_without_one():
    world = WorldConfig()
    scene = sample_scene(world.rack, world.randomization, 6.0, np.random.default_rng(4), TRAINING)
    assert scene.layout is not None and len(scene.detune_cents) == len(scene.layout.notes)
    assert Scene.from_dict(scene.to_dict()) == scene
    old = scene.to_dict()
    del old["layout"]
    assert Scene.from_dict(old).layout is None


def test_the_world_is_built_on_the_scenes_layout():
    world = WorldConfig()
    scene = dataclasses.replace(Scene.nominal(6), layout=WIDE)
    with ChimeWorld(world, scene) as w:
        w.reset(home_pose(TeleopConfig()))
        assert w.n_tubes == 6 and w.config.rack.notes == WIDE.notes and w.config.rack.spacing_m == 0.085
        ys = np.array([w.tube_axis_point(i, 0.0)[1] for i in range(6)])
        assert np.allclose(-np.diff(ys), 0.085, atol=1e-6)  # lowest pitch at +y, 8.5 cm apart
        assert np.allclose(w.tube_lengths_m, tube_lengths_m(world.rack, scene))
        assert w.tube_lengths_m[0] > w.tube_lengths_m[-1]  # the bar law: lower pitch, longer tube
    assert np.allclose(tube_y_positions(world_for_layout(world, WIDE)), ys - ys.mean(), atol=1e-6)
