"""The task-space strike and its rendering with the robot's own model."""

import dataclasses

import numpy as np
import pytest

from pipeline.music.plan import Note, NotePlan
from pipeline.sim.scene import Scene, sample_scene
from pipeline.teleop.demo import UnplayableScene, run_demonstration
from pipeline.teleop.strike import STRIKE_DIM, StrikeTarget
from tests.helpers import make_world


def test_strike_vector_round_trips_and_rejects_bad_vectors():
    target = StrikeTarget("right", np.array([0.3, -0.1, 0.9]), np.array([0.6, 0.8, 0.0]), -0.3, 0.7)
    back = StrikeTarget.from_vector(target.to_vector())
    assert back.arm == "right" and np.allclose(back.tip_touch_m, target.tip_touch_m) and np.allclose(back.travel_dir, target.travel_dir)
    assert back.handle_pitch == pytest.approx(-0.3) and back.speed_mps == pytest.approx(0.7)
    assert StrikeTarget.from_vector(np.r_[0.2, target.to_vector()[1:]]).arm == "left"
    with pytest.raises(ValueError, match="strike vector"):
        StrikeTarget.from_vector(np.zeros(STRIKE_DIM - 1))
    with pytest.raises(ValueError, match="finite"):
        StrikeTarget.from_vector(np.full(STRIKE_DIM, np.nan))


@pytest.mark.parametrize("mode", ["front", "swing_left", "low", "tap"])
def test_rendering_the_demonstrated_strike_vector_reproduces_the_demonstrated_segment(world_config, teleop_config, mode):
    """A policy that predicts the recorded strike vector exactly executes the demonstration's tau."""
    scene = sample_scene(world_config.rack, world_config.randomization, 6.0, np.random.default_rng(3))
    world, operator = make_world(world_config, dataclasses.replace(scene, occluded=(), vibrating=()), teleop_config)
    with world:
        plan = next((p for p in (operator.plan_strike(tube, "left", mode, 0.6) for tube in range(2, 7)) if p is not None), None)
        assert plan is not None, f"no tube of 2..6 strikable in mode {mode}"
        operator.choose_strike = lambda *_a, **_k: plan
        commands = operator.perform(
            NotePlan((Note(world_config.rack.notes[plan.tube], 0.0, 1.0, 0.6, "left"),), lead_in_s=0.7), n_steps=32
        ).commands
        target = StrikeTarget.from_vector(plan.target.to_vector())
        rendered = operator.renderer.segment(target, 0.7, teleop_config.approach_s[0], 32)
    assert np.abs(rendered - commands).max() < 1e-9


def test_a_scene_without_a_playable_tube_is_redrawn_deterministically(world_config, teleop_config):
    busy = dataclasses.replace(world_config, randomization=dataclasses.replace(world_config.randomization, p_vibrating=0.75))
    demos = {}
    for index in range(6):
        demos[index] = run_demonstration(busy, teleop_config, seed=5, episode_index=index)
    redrawn = [i for i, d in demos.items() if d.scene_draws > 1]
    assert redrawn, "expected at least one episode whose first scene had no playable tube"
    again = run_demonstration(busy, teleop_config, seed=5, episode_index=redrawn[0])
    first = demos[redrawn[0]]
    assert again.scene == first.scene and again.scene_draws == first.scene_draws and np.array_equal(again.commands, first.commands)
    assert first.target_tube not in first.scene.vibrating_tubes and first.outcome.success


def test_an_episode_that_never_draws_a_playable_scene_fails_naming_it(world_config, teleop_config):
    hopeless = dataclasses.replace(world_config, randomization=dataclasses.replace(world_config.randomization, p_vibrating=1.0))
    with pytest.raises(UnplayableScene, match="episode 4 .*no playable tube"):
        run_demonstration(hopeless, teleop_config, seed=0, episode_index=4)


def test_consistent_demonstrations_repeat_the_same_strike_for_the_same_scene(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world:
        plans = [operator.plan_strike(3, "right", "front", 0.5) for _ in range(3)]
    assert all(
        np.array_equal(p.solved.q_pre, plans[0].solved.q_pre) and np.array_equal(p.solved.q_through, plans[0].solved.q_through)
        for p in plans
    )
