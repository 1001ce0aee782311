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
from pipeline.sim.config import WorldConfig
from pipeline.sim.mjcf import camera_pose
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import home_pose


def test_believed_scenes_move_the_rack_as_asked(ablation_scenarios):
    scene = ablation_scenarios[0].scene
    rng = np.random.default_rng(0)
    moved = ExpertPerturbation(rack_error_m=0.01).belief_scene(scene, rng, WorldConfig())
    shift = np.subtract(moved.rack_offset_m, scene.rack_offset_m)
    assert math.hypot(shift[0], shift[1]) == pytest.approx(0.01) and shift[2] == 0.0
    blind = ExpertPerturbation(blind=True).belief_scene(scene, rng, WorldConfig())
    assert blind.rack_offset_m == (0.0, 0.0, 0.0) and blind.rack_yaw_deg == 0.0 and blind.occluded == scene.occluded
    assert ExpertPerturbation().belief_scene(scene, rng, WorldConfig()) == scene
    with pytest.raises(ValueError, match=">= 0"):
        ExpertPerturbation(rack_error_m=-0.01)
    assert [p.name for p in expert_rungs(LadderConfig(rack_errors_m=(0.006,), joint_offsets_rad=(0.01,)))] == [
        "expert",
        "expert_rack_error_6mm",
        "expert_joint_offset_0.01rad",
        "expert_camera_blind",
        "expert_blind",
    ]


def _pixel(world_config, scene, point_in_rack: np.ndarray) -> np.ndarray:
    """Pixel (u, v) of a point given in the rack frame, seen by the scene's camera (pinhole)."""
    yaw = math.radians(scene.rack_yaw_deg)
    rotation = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    world_point = np.asarray(world_config.rack.position_m) + np.asarray(scene.rack_offset_m) + rotation @ point_in_rack
    position, axes = camera_pose(world_config.camera, scene.camera_offset_m, scene.camera_lookat_offset_m)
    x, y, z = axes.T @ (world_point - position)
    focal = world_config.camera.height / 2.0 / math.tan(math.radians(world_config.camera.fovy_deg) / 2.0)
    return np.array([focal * x / -z, focal * y / -z])


def test_the_camera_blind_belief_puts_the_rack_where_the_jittered_camera_sees_it(ablation_scenarios, world_config):
    scene = dataclasses.replace(
        ablation_scenarios[0].scene, camera_offset_m=(0.006, -0.008, 0.005), camera_lookat_offset_m=(0.0, 0.015, -0.012)
    )
    belief = ExpertPerturbation(camera_blind=True).belief_scene(scene, np.random.default_rng(0), world_config)
    assert belief.camera_offset_m == (0.0, 0.0, 0.0) and belief.camera_lookat_offset_m == (0.0, 0.0, 0.0)
    shift_mm = 1000 * np.linalg.norm(np.subtract(belief.rack_offset_m, scene.rack_offset_m))
    assert shift_mm > 5.0  # the jitter is not negligible: this is what a camera-blind detector gets wrong
    corners = [np.array([0.0, y, z]) for y in (-0.2, 0.2) for z in (-0.1, -0.25)]  # the struck region of the tubes
    for corner in corners:  # the believed rack through the nominal camera = the true rack through the jittered one
        assert np.abs(_pixel(world_config, belief, corner) - _pixel(world_config, scene, corner)).max() < 0.3
    assert (
        np.abs(
            _pixel(world_config, scene, corners[0])
            - _pixel(
                world_config,
                dataclasses.replace(scene, camera_offset_m=(0.0, 0.0, 0.0), camera_lookat_offset_m=(0.0, 0.0, 0.0)),
                corners[0],
            )
        ).max()
        > 1.0
    )
    unjittered = dataclasses.replace(scene, camera_offset_m=(0.0, 0.0, 0.0), camera_lookat_offset_m=(0.0, 0.0, 0.0))
    same = ExpertPerturbation(camera_blind=True).belief_scene(unjittered, np.random.default_rng(0), world_config)
    assert np.allclose(same.rack_offset_m, unjittered.rack_offset_m, atol=1e-9) and same.rack_yaw_deg == pytest.approx(
        unjittered.rack_yaw_deg
    )


def test_camera_pose_is_the_pose_mujoco_gives_the_ego_camera(ablation_scenarios, world_config):
    import mujoco

    scene = dataclasses.replace(
        ablation_scenarios[0].scene, camera_offset_m=(0.006, -0.008, 0.005), camera_lookat_offset_m=(0.0, 0.015, -0.012)
    )
    with ChimeWorld(world_config, scene) as world:
        mujoco.mj_forward(world.model, world.data)
        camera = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, "ego")
        position, axes = camera_pose(world_config.camera, scene.camera_offset_m, scene.camera_lookat_offset_m)
        assert np.allclose(world.data.cam_xpos[camera], position, atol=1e-5)
        assert np.allclose(world.data.cam_xmat[camera].reshape(3, 3), axes, atol=1e-5)


def _segments(controller, scenario, world_config, teleop):
    with ChimeWorld(
        dataclasses.replace(world_config, rack=dataclasses.replace(world_config.rack, notes=scenario.notes)), scenario.scene
    ) as world:
        world.reset(home_pose(teleop))
        controller.begin(world, scenario)
        return controller.act(Observation(world.render(), world.joint_positions(), np.zeros(53)))


def test_perturbed_experts_differ_from_the_expert_as_designed(ablation_scenarios, world_config, teleop_config):
    scenario = ablation_scenarios[0]
    expert = _segments(ExpertController(teleop_config), scenario, world_config, teleop_config)
    offset = _segments(
        PerturbedExpertController(teleop_config, ExpertPerturbation(joint_offset_rad=0.01)), scenario, world_config, teleop_config
    )
    diff = offset - expert
    assert np.allclose(diff, diff[0]) and 0 < np.abs(diff[0]).max() < 0.06
    moved = _segments(
        PerturbedExpertController(teleop_config, ExpertPerturbation(rack_error_m=0.02)), scenario, world_config, teleop_config
    )
    assert np.abs(moved - expert).max() > 0.01
    unperturbed = _segments(PerturbedExpertController(teleop_config, ExpertPerturbation()), scenario, world_config, teleop_config)
    assert np.array_equal(unperturbed, expert)


def test_consistent_demonstrations_stay_inside_the_joint_tolerance_and_jittered_ones_do_not(world_config):
    config = LadderConfig(consistency_scenes=6)
    consistent = demonstration_consistency(world_config, TeleopConfig(), config)
    jittered = demonstration_consistency(world_config, TeleopConfig(strike_jitter=1.0), config)
    assert consistent["median_rad"] < 0.01 < jittered["median_rad"], (consistent, jittered)


def test_run_ladder_writes_every_rung_and_resumes(tmp_path, world_config, teleop_config):
    config = LadderConfig(
        suite="ablation", trials=2, rack_errors_m=(0.02,), joint_offsets_rad=(), blind=True, camera_blind=False, consistency_scenes=2
    )
    evaluate = EvaluateConfig(workers=1, latency_calls=1, latency_warmup=0, bootstrap=50, save_audio=False)
    result = run_ladder(tmp_path, world_config, teleop_config, evaluate, config, progress=False)
    assert [r["rung"] for r in result["rungs"]] == ["expert", "expert_rack_error_20mm", "expert_blind"]
    assert all(r["n"] == 2 for r in result["rungs"]) and result["rungs"][0]["acc_a"]["mean"] == 1.0
    saved = json.loads((tmp_path / "ladder.json").read_text())
    assert saved["rungs"] == result["rungs"]
    assert "| expert_blind | reference |" in (tmp_path / "ladder.md").read_text()
    again = run_ladder(tmp_path, world_config, teleop_config, evaluate, config, progress=False)  # every trial file is reused
    assert again["rungs"] == result["rungs"]
