"""The arms' strike reflex: a strike forgives depth error without turning into a push."""

import dataclasses

import mujoco
import numpy as np
import pytest

from pipeline.sim.config import RecoilConfig
from pipeline.sim.outcome import assess_strike
from pipeline.sim.recoil import StrikeRecoil
from pipeline.sim.scene import sample_scene
from pipeline.teleop.operator import home_pose
from tests.helpers import make_world


def _strike_with_depth_error(world_config, teleop_config, depth_m: float):
    """The demonstrated front strike on tube 2, its touch point moved `depth_m` along the travel
    (> 0: aimed through the tube, as a policy that puts the rack too far does)."""
    scene = sample_scene(world_config.rack, world_config.randomization, 6.0, np.random.default_rng(3))
    world, operator = make_world(world_config, dataclasses.replace(scene, occluded=(), vibrating=()), teleop_config)
    with world:
        plan = operator.plan_strike(2, "left", "front", 0.5, jitter=False)
        target = dataclasses.replace(plan.target, tip_touch_m=plan.target.tip_touch_m + depth_m * plan.target.travel_dir)
        world.reset(home_pose(teleop_config))
        for command in operator.renderer.segment(target, 0.7, teleop_config.approach_s[0], 40):
            world.step(command)
        events = world.events()
        reflexes = dict(world.recoil.reflexes)
    strikes = [e for e in events if e.kind == "strike"]
    return assess_strike(events, 2, world_config.contacts), strikes, reflexes


@pytest.mark.parametrize("depth_m", [-0.015, 0.0, 0.01, 0.02])
def test_a_strike_mis_aimed_in_depth_still_rebounds_cleanly(world_config, teleop_config, depth_m):
    """Aimed 15 mm short of the tube (inside the drive's overshoot) or up to 20 mm through it, the
    strike touches once for a few ms and rebounds: a clean, unmuted strike, one reflex."""
    outcome, strikes, reflexes = _strike_with_depth_error(world_config, teleop_config, depth_m)
    assert outcome.success, outcome.reason
    assert len(strikes) == 1 and strikes[0].t_end_s - strikes[0].t_start_s <= 0.006 and not strikes[0].muted
    assert reflexes == {"left": 1, "right": 0}


def test_without_the_reflex_a_strike_aimed_through_the_tube_is_a_push_that_mutes_it(world_config, teleop_config):
    """The bare position servo drives on into the tube: the contact outlasts `max_dwell_s`, which
    damps the tube, and Acc_a calls it muted. The strike criterion itself forgives nothing."""
    bare = dataclasses.replace(world_config, arms=dataclasses.replace(world_config.arms, recoil=RecoilConfig(enabled=False)))
    outcome, strikes, reflexes = _strike_with_depth_error(bare, teleop_config, 0.01)
    assert strikes[0].t_end_s - strikes[0].t_start_s > world_config.contacts.max_dwell_s and strikes[0].muted
    assert outcome.reason == "muted" and reflexes == {"left": 0, "right": 0}


def _joint_addresses(model):
    from pipeline.sim.world import JOINT_NAMES

    ids = [model.joint(name).id for name in JOINT_NAMES]
    return np.array([model.jnt_qposadr[j] for j in ids]), np.array([model.jnt_dofadr[j] for j in ids])


@pytest.fixture()
def recoil_setup(world_config):
    from pipeline.sim.mjcf import build_mjcf
    from pipeline.sim.scene import Scene

    model = mujoco.MjModel.from_xml_string(build_mjcf(world_config, Scene.nominal(len(world_config.rack.notes))))
    data = mujoco.MjData(model)
    touch = int(model.sensor_adr[model.sensor("left_touch").id])
    qpos_adr, qvel_adr = _joint_addresses(model)
    data.qpos[qpos_adr] = 0.0
    data.qvel[qvel_adr] = 0.0
    return StrikeRecoil(model, RecoilConfig(trigger_n=0.2, back_off_s=0.04), qpos_adr, qvel_adr), data, touch, model, qvel_adr


def test_the_wall_clamps_the_command_behind_the_touch_and_vanishes_when_the_command_comes_back(recoil_setup):
    recoil, data, touch, _, qvel_adr = recoil_setup
    data.qvel[qvel_adr[0]] = 1.0  # left arm at q = 0, moving along j1 at 1 rad/s
    command = np.full(12, 0.1)
    assert np.array_equal(recoil.control(command, data), command)  # no touch: the command passes
    data.sensordata[touch] = 1.0
    ctrl = recoil.control(command, data)
    assert ctrl[0] == pytest.approx(-0.04) and np.allclose(ctrl[1:], 0.1)  # j1 clamped 0.04 s of motion behind the touch
    data.sensordata[touch] = 0.0
    assert recoil.control(np.full(12, -0.03), data)[0] == pytest.approx(-0.04)  # still ahead of the wall
    back = np.full(12, -0.05)
    assert np.array_equal(recoil.control(back, data), back)  # behind the wall: it vanishes
    assert np.array_equal(recoil.control(command, data), command)
    assert recoil.reflexes == {"left": 1, "right": 0}


def test_a_resting_mallet_does_not_recoil_and_a_disabled_reflex_never_acts(recoil_setup):
    recoil, data, touch, model, qvel_adr = recoil_setup
    data.sensordata[touch] = 5.0  # a swinging tube runs into a mallet at rest: a mute, not a strike
    command = np.full(12, 0.1)
    assert np.array_equal(recoil.control(command, data), command)
    off = StrikeRecoil(model, RecoilConfig(enabled=False), *_joint_addresses(model))
    data.qvel[qvel_adr[:6]] = 1.0  # moving
    assert np.array_equal(off.control(command, data), command) and off.reflexes == {"left": 0, "right": 0}
    with pytest.raises(ValueError, match="recoil"):
        RecoilConfig(back_off_s=0.0)
