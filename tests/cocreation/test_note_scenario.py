"""One scenario builder for a planned note (`cocreation.perform.note_scenario`), used by the
co-creation study and the live loop: the scene's own rack and the arm that reaches the tube."""

import dataclasses

import numpy as np
import pytest

from cocreation.perform import note_scenario, perform, reachability, scene_notes
from evaluation.controller_spec import ControllerSpec
from pipeline.music.plan import Note, NotePlan
from pipeline.sim.config import LayoutConfig
from pipeline.sim.scene import sample_scene


@pytest.fixture(scope="module")
def drawn_scene(world_config):
    """A scene on a drawn rack layout shorter than `world.rack`, nothing occluded or vibrating."""
    layouts = LayoutConfig(enabled=True, tube_counts=(4,))
    for seed in range(100):
        scene = sample_scene(world_config.rack, world_config.randomization, 0.0, np.random.default_rng(seed), layouts)
        if scene.layout.notes[0] != world_config.rack.notes[0]:  # every slot holds another note than on world.rack
            return dataclasses.replace(scene, occluded=(), vibrating=())
    raise AssertionError("no drawn layout starts above world.rack's first note")


def _build(world_config, teleop_config, scene, reachable, pitch, hand=None):
    return note_scenario(
        world_config,
        teleop_config,
        scene,
        reachable,
        suite="cocreate",
        index=3,
        seed=11,
        pitch=pitch,
        hand=hand,
        velocity=0.6,
        lead_s=0.75,
        tempo_bpm=100.0,
    )


def test_the_target_is_the_pitch_s_tube_on_the_scene_s_own_rack(world_config, teleop_config, drawn_scene):
    notes = scene_notes(world_config, drawn_scene)
    assert notes == drawn_scene.layout.notes and len(notes) == 4 != len(world_config.rack.notes)
    reach = {arm: [True] * len(notes) for arm in ("left", "right")}
    pitch = notes[2]
    scenario = _build(world_config, teleop_config, drawn_scene, reach, pitch)
    assert scenario.notes == notes and scenario.target_tube == 2 and scenario.target_note == pitch
    assert world_config.rack.notes.index(pitch) != 2  # the configured rack would have struck another slot
    assert scenario.constraints.shape == (43,) and scenario.onset_s == 0.75 and scenario.velocity == 0.6
    again = _build(world_config, teleop_config, drawn_scene, reach, pitch)
    assert again.seed == scenario.seed and _build(world_config, teleop_config, drawn_scene, reach, notes[1]).seed == scenario.seed
    with pytest.raises(ValueError, match=f"'{world_config.rack.notes[0]}' is not on the scene's rack"):
        _build(world_config, teleop_config, drawn_scene, reach, world_config.rack.notes[0])


def test_the_arm_is_the_plan_s_unless_only_the_other_reaches_the_tube(world_config, teleop_config, drawn_scene):
    notes = scene_notes(world_config, drawn_scene)
    both = {"left": [True] * 4, "right": [True] * 4}
    only_right = {"left": [True, True, False, True], "right": [True] * 4}
    neither = {"left": [True, True, False, True], "right": [True, True, False, True]}
    assert _build(world_config, teleop_config, drawn_scene, both, notes[2], "left").hand == "left"
    assert _build(world_config, teleop_config, drawn_scene, only_right, notes[2], "left").hand == "right"
    assert _build(world_config, teleop_config, drawn_scene, neither, notes[2], "left").hand == "left"  # nothing better to switch to
    assert _build(world_config, teleop_config, drawn_scene, both, notes[3]).hand == "left"  # no plan hand: the tube's half
    assert _build(world_config, teleop_config, drawn_scene, both, notes[0]).hand == "right"


def test_the_expert_performs_a_planned_note_on_a_drawn_layout(world_config, teleop_config, drawn_scene):
    """Closed loop: the strike sounds the planned pitch on the drawn rack (a real trial in the simulator)."""
    notes = scene_notes(world_config, drawn_scene)
    reach = reachability(world_config, drawn_scene, teleop_config)
    pitch = next(n for i, n in enumerate(notes) if reach["left"][i] or reach["right"][i])
    response = NotePlan((Note(pitch, 0.0, velocity=0.6),), tempo_bpm=100.0)
    audio, rows = perform(ControllerSpec("expert").build(teleop_config), world_config, teleop_config, drawn_scene, response, [], reach, 0)
    assert rows[0]["success"] and [note for _, note in rows[0]["sounded"]] == [pitch]
    assert audio.dtype == np.float32 and np.abs(audio).max() > 0
