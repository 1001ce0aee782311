"""The learnability ladder: perturbed experts and demonstration consistency."""

import dataclasses
import json
import math

import numpy as np
import pytest

from evaluation.config import EvaluateConfig, LadderConfig
from evaluation.controllers import ExpertController, Observation
from evaluation.ladder import demonstration_consistency, expert_rungs, run_ladder
from evaluation.perturbed_expert import ExpertPerturbation, PerturbedExpertController
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.operator import TeleopConfig, home_pose


def test_believed_scenes_move_the_rack_as_asked(ablation_scenarios):
    scene = ablation_scenarios[0].scene
    rng = np.random.default_rng(0)
    moved = ExpertPerturbation(rack_error_m=0.01).belief_scene(scene, rng)
    shift = np.subtract(moved.rack_offset_m, scene.rack_offset_m)
    assert math.hypot(shift[0], shift[1]) == pytest.approx(0.01) and shift[2] == 0.0
    blind = ExpertPerturbation(blind=True).belief_scene(scene, rng)
    assert blind.rack_offset_m == (0.0, 0.0, 0.0) and blind.rack_yaw_deg == 0.0 and blind.occluded == scene.occluded
    assert ExpertPerturbation().belief_scene(scene, rng) == scene
    with pytest.raises(ValueError, match=">= 0"):
        ExpertPerturbation(rack_error_m=-0.01)
    assert [p.name for p in expert_rungs(LadderConfig(rack_errors_m=(0.006,), joint_offsets_rad=(0.01,)))] == [
        "expert", "expert_rack_error_6mm", "expert_joint_offset_0.01rad", "expert_blind"]


def _segments(controller, scenario, world_config, teleop):
    with ChimeWorld(dataclasses.replace(world_config, rack=dataclasses.replace(world_config.rack, notes=scenario.notes)), scenario.scene) as world:
        world.reset(home_pose(teleop))
        controller.begin(world, scenario)
        return controller.act(Observation(world.render(), world.joint_positions(), np.zeros(53)))


def test_perturbed_experts_differ_from_the_expert_as_designed(ablation_scenarios, world_config, teleop_config):
    scenario = ablation_scenarios[0]
    expert = _segments(ExpertController(teleop_config), scenario, world_config, teleop_config)
    offset = _segments(PerturbedExpertController(teleop_config, ExpertPerturbation(joint_offset_rad=0.01)), scenario, world_config, teleop_config)
    diff = offset - expert
    assert np.allclose(diff, diff[0]) and 0 < np.abs(diff[0]).max() < 0.06
    moved = _segments(PerturbedExpertController(teleop_config, ExpertPerturbation(rack_error_m=0.02)), scenario, world_config, teleop_config)
    assert np.abs(moved - expert).max() > 0.01
    unperturbed = _segments(PerturbedExpertController(teleop_config, ExpertPerturbation()), scenario, world_config, teleop_config)
    assert np.array_equal(unperturbed, expert)


def test_consistent_demonstrations_stay_inside_the_joint_tolerance_and_jittered_ones_do_not(world_config):
    config = LadderConfig(consistency_scenes=6)
    consistent = demonstration_consistency(world_config, TeleopConfig(), config)
    jittered = demonstration_consistency(world_config, TeleopConfig(strike_jitter=1.0), config)
    assert consistent["median_rad"] < 0.01 < jittered["median_rad"], (consistent, jittered)


def test_run_ladder_writes_every_rung_and_resumes(tmp_path, world_config, teleop_config):
    config = LadderConfig(suite="ablation", trials=2, rack_errors_m=(0.02,), joint_offsets_rad=(), blind=True, consistency_scenes=2)
    evaluate = EvaluateConfig(workers=1, latency_calls=1, latency_warmup=0, bootstrap=50, save_audio=False)
    result = run_ladder(tmp_path, world_config, teleop_config, evaluate, config, progress=False)
    assert [r["rung"] for r in result["rungs"]] == ["expert", "expert_rack_error_20mm", "expert_blind"]
    assert all(r["n"] == 2 for r in result["rungs"]) and result["rungs"][0]["acc_a"]["mean"] == 1.0
    saved = json.loads((tmp_path / "ladder.json").read_text())
    assert saved["rungs"] == result["rungs"]
    assert "| expert_blind | reference |" in (tmp_path / "ladder.md").read_text()
    again = run_ladder(tmp_path, world_config, teleop_config, evaluate, config, progress=False)  # every trial file is reused
    assert again["rungs"] == result["rungs"]
