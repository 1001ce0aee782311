import numpy as np
import pytest

from pipeline.music.plan import Note, NotePlan
from pipeline.sim.outcome import assess_strike
from pipeline.sim.scene import Scene, Vibration, sample_scene
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.demo import run_demonstration
from pipeline.teleop.modes import STRIKE_MODES
from pipeline.teleop.operator import InfeasibleStrike
from pipeline.teleop.trajectory import Keyframe, sample
from tests.helpers import make_world, run_commands


def test_ik_reaches_a_pre_strike_pose_for_every_tube_with_both_arms(world_config, teleop_config):
    for seed in range(4):
        scene = sample_scene(world_config.rack, world_config.randomization, 6.0, np.random.default_rng(seed))
        world, operator = make_world(world_config, scene, teleop_config, seed)
        with world:
            for tube in range(world.n_tubes):
                target, _ = operator.strike_target(tube, "left", STRIKE_MODES["front"], 0.5, lambda width: 0.0)
                pre = target.tip_touch_m - teleop_config.standoff_m * target.travel_dir
                for arm in ("left", "right"):
                    result = operator.iks[arm].solve(pre, target.handle_axis(), operator.home_arm[arm], operator.home_arm[arm])
                    assert result.converged, (seed, tube, arm, result)
                    tip, _ = operator.iks[arm].forward(result.q)
                    assert np.linalg.norm(tip - pre) < 1e-3


@pytest.mark.parametrize("mode", sorted(STRIKE_MODES))
def test_each_strike_mode_hits_its_target(mode, world_config):
    teleop = TeleopConfig(modes=(mode,))
    results = []
    for index in range(8):  # the first two episodes whose target this mode can reach
        try:
            results.append(run_demonstration(world_config, teleop, seed=11, episode_index=index))
        except InfeasibleStrike:
            continue
        if len(results) == 2:
            break
    assert len(results) == 2
    for demo in results:
        assert demo.strike.mode == mode
        assert demo.outcome.success, (mode, demo.outcome, [e.to_dict() for e in demo.events])


def test_strike_modes_produce_different_joint_trajectories(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world:
        plans = {m: operator.plan_strike(3, "right", m, jitter=False) for m in STRIKE_MODES}
    assert all(p is not None for p in plans.values())
    names = sorted(plans)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            gap = np.abs(
                np.concatenate([plans[a].solved.q_pre, plans[a].solved.q_through])
                - np.concatenate([plans[b].solved.q_pre, plans[b].solved.q_through])
            ).max()
            speed_gap = abs(plans[a].target.speed_mps - plans[b].target.speed_mps)
            assert gap > np.radians(2.0) or speed_gap > 0.2, f"modes {a} and {b} are indistinguishable"


def _strike(world, operator, tube, arm, note, velocity=0.5):
    plan = operator.plan_strike(tube, arm, "front", velocity, jitter=False)
    operator.choose_strike = lambda *_args, **_kw: plan  # force this exact strike
    performance = operator.perform(NotePlan((Note(note, 0.0, 1.0, velocity, arm),), lead_in_s=0.6), n_steps=32)
    return run_commands(world, performance.commands)


def test_a_strike_on_the_wrong_tube_is_detected_as_wrong(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world:
        events = _strike(world, operator, tube=4, arm="right", note="G4")
    wrong = assess_strike(events, target_tube=3, config=world_config.contacts)
    right = assess_strike(events, target_tube=4, config=world_config.contacts)
    assert not wrong.success and wrong.reason == "wrong_tube_first" and wrong.first_tube == 4
    assert right.success, right


def test_a_swinging_tube_running_into_a_resting_mallet_is_a_muting_contact(world_config, teleop_config):
    tube = 3
    scene = Scene(**{**Scene.nominal(7).__dict__, "vibrating": (Vibration(tube, 4.0, 0.0, -np.pi / 2),)})
    world, operator = make_world(world_config, scene, teleop_config)
    with world:
        # rest the right mallet 8 mm in front of the tube's resting surface at mid height
        target, _ = operator.strike_target(tube, "right", STRIKE_MODES["front"], 0.5, lambda width: 0.0)
        rest = operator.iks["right"].solve(
            target.tip_touch_m - 0.008 * target.travel_dir, target.handle_axis(), operator.home_arm["right"], operator.home_arm["right"]
        )
        assert rest.converged
        q = operator.home.copy()
        q[6:] = rest.q
        world.reset(q)  # arm already at rest there; the tube starts swinging away and comes back
        events = run_commands(world, np.tile(q, (30, 1)))
    mutes = [e for e in events if e.kind == "mute" and e.tube == tube]
    assert mutes and all(e.approach_speed_mps < world_config.contacts.strike_speed_min_mps for e in mutes)
    assert not any(e.kind == "strike" for e in events)
    assert assess_strike(events, tube, world_config.contacts).reason == "muted"


def test_impulse_grows_with_strike_velocity(world_config, teleop_config):
    impulses = []
    for velocity in (0.0, 1.0):
        world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
        with world:
            events = _strike(world, operator, tube=3, arm="left", note="F4", velocity=velocity)
        impulses.append(max(e.impulse_ns for e in events if e.kind == "strike"))
    assert impulses[1] > 1.2 * impulses[0], impulses


def test_perform_plays_a_multi_note_plan_alternating_arms_on_time(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config, seed=2)
    # at 150 BPM one arm cannot retreat and re-approach within a beat, so the arms must alternate
    pitches = ["D4", "G4", "E4", "A4", "F4"]
    plan = NotePlan(tuple(Note(p, float(i), 1.0, 0.6) for i, p in enumerate(pitches)), tempo_bpm=150.0)
    with world:
        performance = operator.perform(plan)
        events = run_commands(world, np.vstack([performance.commands, np.tile(performance.commands[-1], (10, 1))]))
    strikes = [e for e in events if e.kind == "strike"]
    assert [world_config.rack.notes[e.tube] for e in strikes] == pitches
    arms = [s.plan.arm for s in performance.strikes]
    assert all(a != b for a, b in zip(arms, arms[1:])), arms
    for scheduled, event in zip(performance.strikes, strikes):
        # within 100 ms: the position-controlled arm trails its command (most in the slow high/tap drives)
        assert abs(event.t_start_s - plan.onset_s(plan.notes[scheduled.note_index])) < 0.1


def test_the_arm_is_drawn_at_random_among_feasible_ones(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config, seed=5)
    with world:
        arms = [operator.choose_strike(3, 0.5).arm for _ in range(40)]  # the centre tube suits both
    assert 10 <= arms.count("left") <= 30, arms


def test_a_note_not_on_the_rack_is_infeasible(world_config, teleop_config):
    world, operator = make_world(world_config, Scene.nominal(7), teleop_config)
    with world, pytest.raises(InfeasibleStrike, match="C6"):
        operator.perform(NotePlan((Note("C6", 0.0),)))


def test_keyframe_sampling_holds_ends_and_is_smooth():
    frames = [Keyframe(0.0, np.zeros(2)), Keyframe(1.0, np.ones(2)), Keyframe(1.5, np.array([2.0, 0.0]), "linear")]
    q = sample(frames, np.array([-1.0, 0.0, 0.5, 1.0, 1.25, 2.0]))
    np.testing.assert_allclose(q[:, 0], [0.0, 0.0, 0.5, 1.0, 1.5, 2.0])
    with pytest.raises(ValueError, match="increasing"):
        sample([Keyframe(1.0, np.zeros(1)), Keyframe(1.0, np.ones(1))], np.zeros(1))


def test_bad_teleop_config_is_rejected():
    with pytest.raises(ValueError, match="unknown strike mode"):
        TeleopConfig(modes=("front", "karate_chop"))
