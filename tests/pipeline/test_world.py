import mujoco
import numpy as np
import pytest

from pipeline.sim.config import PENTATONIC5, RackConfig, WorldConfig
from pipeline.sim.mjcf import build_mjcf, tube_y_positions
from pipeline.sim.scene import Scene, Vibration, sample_scene
from pipeline.sim.world import N_JOINTS
from tests.helpers import make_world


@pytest.mark.parametrize("notes", [PENTATONIC5, ("C4", "D4", "E4", "F4", "G4", "A4", "B4")])
def test_world_builds_and_renders(notes, teleop_config):
    config = WorldConfig(rack=RackConfig(notes=notes))
    world, operator = make_world(config, Scene.nominal(len(notes)), teleop_config)
    with world:
        assert world.n_tubes == len(notes)
        assert world.model.nu == N_JOINTS
        assert world.model.nq == N_JOINTS + 2 + 4 * len(notes)  # arms, sprung mallet heads, ball joints
        frame = world.render()
        assert frame.shape == (128, 128, 3) and frame.dtype == np.uint8
        assert frame.std() > 10, "the egocentric frame should show a scene, not a flat colour"
        for i in range(len(notes) - 1):  # lower notes hang at +y, longer
            assert world.tube_axis_point(i, 0.0)[1] > world.tube_axis_point(i + 1, 0.0)[1]
            assert world.tube_lengths_m[i] > world.tube_lengths_m[i + 1]


def test_only_mallets_tubes_frame_and_occluders_collide(world_config):
    scene = Scene(**{**Scene.nominal(7).__dict__, "occluded": (2,)})
    model = mujoco.MjModel.from_xml_string(build_mjcf(world_config, scene))
    colliding = {
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
        for g in range(model.ngeom)
        if model.geom_contype[g] or model.geom_conaffinity[g]
    }
    expected = {"left_mallet", "right_mallet", "crossbar", "post_left", "post_right", "occluder2"} | {f"tube{i}" for i in range(7)}
    assert colliding == expected


def test_scene_sampling_is_seeded_and_within_ranges(world_config):
    rnd = world_config.randomization
    a = sample_scene(world_config.rack, rnd, 6.0, np.random.default_rng(3))
    b = sample_scene(world_config.rack, rnd, 6.0, np.random.default_rng(3))
    c = sample_scene(world_config.rack, rnd, 6.0, np.random.default_rng(4))
    assert a == b and a != c
    for seed in range(30):
        s = sample_scene(world_config.rack, rnd, 6.0, np.random.default_rng(seed))
        assert abs(s.rack_yaw_deg) <= rnd.rack_yaw_deg and len(s.occluded) <= rnd.max_occluded
        assert all(abs(x) <= rnd.rack_xy_m for x in s.rack_offset_m[:2]) and all(abs(d) <= 6.0 for d in s.detune_cents)
        assert Scene.from_dict(s.to_dict()) == s


def test_residual_vibration_swings_the_tube(world_config, teleop_config):
    scene = Scene(**{**Scene.nominal(7).__dict__, "vibrating": (Vibration(2, 1.2, 30.0, np.pi / 2),)})
    world, operator = make_world(world_config, scene, teleop_config)
    with world:
        swing = world.tube_swing_deg()
        assert swing[2] == pytest.approx(1.2, abs=0.05) and swing[[0, 1, 3]].max() < 1e-6


def test_step_tracks_joint_targets(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world:
        target = operator.home + np.radians(5.0)
        for _ in range(20):
            world.step(target)
        np.testing.assert_allclose(world.joint_positions(), target, atol=np.radians(0.5))


def test_tube_positions_are_centred():
    ys = tube_y_positions(WorldConfig())
    assert ys.sum() == pytest.approx(0.0) and np.allclose(-np.diff(ys), 0.065)
