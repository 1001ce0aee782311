import json

import numpy as np
import pytest

from evaluation.scenarios import Scenario, SuiteGroup, expand, load_suite, read_scenarios, write_scenarios
from infra.config_loading import ConfigError
from pipeline.sim.layouts import RackLayout
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.operator import home_pose


def test_builtin_suites_load_with_the_papers_sizes():
    assert sum(g.trials for g in load_suite("default").groups) == 100
    assert sum(g.trials for g in load_suite("ablation").groups) == 90  # the paper's 30 scenes three times over: n >= 90 pairs a variant
    gen = load_suite("generalisation")
    assert [g.name for g in gen.groups] == ["pentatonic-rack", "dim-light", "camera-shift", "distractors", "wide-rack"]
    assert gen.limited(2).groups[0].trials == 2


def test_expansion_is_deterministic_feasible_and_round_trips(world_config, teleop_config, ablation_scenarios, tmp_path):
    again = expand(load_suite("ablation"), world_config, teleop_config, max_trials=3)
    assert [s.to_dict() for s in again] == [s.to_dict() for s in ablation_scenarios]
    for s in ablation_scenarios:
        assert s.scene.occluded == () and s.scene.vibrating == ()  # the ablation group switches them off
        assert s.target_tube not in s.scene.occluded and s.hand in ("left", "right") and s.expert_mode
        assert 0.65 <= s.onset_s <= 0.9 and s.constraints.shape == (43,)
    write_scenarios(tmp_path / "a.json", load_suite("ablation"), ablation_scenarios)
    name, loaded = read_scenarios(tmp_path / "a.json")
    assert name == "ablation" and [s.to_dict() for s in loaded] == [s.to_dict() for s in ablation_scenarios]
    assert isinstance(loaded[0], Scenario) and np.array_equal(loaded[0].constraints, ablation_scenarios[0].constraints)


def test_pinned_fields_and_group_shifts_are_applied(world_config, teleop_config, tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("""
name: mine
seed: 5
groups:
  - {name: penta, trials: 1, notes: [C4, D4, E4, G4, A4], light_scale: 0.5}
  - {name: clutter, trials: 1, distractors: 3, camera_shift_m: [0.0, 0.02, 0.0]}
scenarios:
  - {index: 1, target: F4, hand: left, occluded: [A4], rack_yaw_deg: 4.0}
""")
    penta, clutter = expand(load_suite(path), world_config, teleop_config)
    assert penta.notes == ("C4", "D4", "E4", "G4", "A4") and penta.group == "penta"
    assert clutter.target_note == "F4" and clutter.hand == "left" and clutter.scene.occluded == (5,) and clutter.scene.rack_yaw_deg == 4.0
    assert len(clutter.distractors) == 3
    frames = []
    for distractors in (clutter.distractors, ()):
        with ChimeWorld(world_config, clutter.scene, distractors) as world:
            world.reset(home_pose(teleop_config))
            frames.append(world.render())
        if distractors:
            assert world.model.geom("distractor2").contype == 0 and world.model.geom("distractor2").conaffinity == 0  # visual only
    assert (frames[0] != frames[1]).any(axis=-1).sum() > 20  # the objects are in view


@pytest.mark.parametrize(
    "text, message",
    [
        ("name: x\nseed: 1\ngroups: []\n", "groups must be non-empty"),
        ("name: x\nseed: 1\ngroups: [{name: a, trials: 2, colour: red}]\n", "colour"),
        ("name: x\nseed: one\ngroups: [{name: a, trials: 2}]\n", "seed"),
        ("name: x\nseed: 1\ngroups: [{name: a, trials: 2}]\nscenarios: [{index: 5}]\n", "index 5 outside"),
        ("name: x\nseed: 1\ngroups: [{name: a, trials: 1, randomization: {p_wobble: 0.1}}]\n", "unknown randomization"),
    ],
)
def test_bad_suite_files_are_rejected_naming_the_file_and_field(world_config, teleop_config, tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as info:
        expand(load_suite(path), world_config, teleop_config)
    assert "bad.yaml" in str(info.value) or "randomization" in message


def test_unknown_suite_and_foreign_scenario_files_are_reported(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such built-in suite"):
        load_suite("nonesuch")
    (tmp_path / "s.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(ConfigError, match="expected format"):
        read_scenarios(tmp_path / "s.json")


def test_suites_fix_or_draw_rack_layouts_and_say_which_are_held_out(teleop_config):
    from pipeline.sim.config import LayoutConfig, WorldConfig

    world = WorldConfig(layouts=LayoutConfig(enabled=True))
    gen = expand(load_suite("generalisation").limited(1), world, teleop_config)
    by_group = {s.group: s for s in gen}
    assert by_group["pentatonic-rack"].notes == ("C4", "D4", "E4", "G4", "A4") and not by_group["pentatonic-rack"].trained_layout
    assert by_group["wide-rack"].scene.layout.spacing_m == 0.085 and not by_group["wide-rack"].trained_layout
    assert by_group["dim-light"].trained_layout and by_group["dim-light"].scene.layout.notes == world.rack.notes
    drawn = expand(load_suite("validation-layouts").limited(6), world, teleop_config)
    assert len({s.scene.layout for s in drawn}) > 1 and all(s.trained_layout for s in drawn)
    assert all(len(s.scene.detune_cents) == len(s.notes) and s.target_tube < len(s.notes) for s in drawn)
    row = drawn[0].to_row()
    assert row["n_tubes"] == len(drawn[0].notes) and row["rack_spacing_m"] == drawn[0].scene.layout.spacing_m
    # with layouts off (the fixed-rack collection), only the configured rack counts as trained
    fixed = expand(load_suite("validation-layouts").limited(6), WorldConfig(), teleop_config)
    assert [s.scene.layout for s in fixed] == [s.scene.layout for s in drawn]  # the suite draws layouts either way
    assert [s.trained_layout for s in fixed] == [s.scene.layout == RackLayout(WorldConfig().rack.notes, 0.065) for s in fixed]


def test_a_group_cannot_both_draw_and_fix_its_layout():
    with pytest.raises(ConfigError, match="layouts: true"):
        SuiteGroup("g", 1, notes=("C4", "D4"), layouts=True)
