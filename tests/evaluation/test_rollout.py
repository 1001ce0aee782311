import dataclasses

import numpy as np
import pytest

from evaluation.controllers import ExpertController, Observation, PolicyController
from evaluation.errors import error_label
from evaluation.rollout import _Tracker, run_trial
from evaluation.strike_mode import classify_mode, travel_yaw_deg
from pipeline.sim.outcome import StrikeOutcome
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.operator import ScriptedOperator, home_pose
from training.checkpoints import CheckpointError


class Frozen:
    """Never moves: holds the measured pose."""

    name, mode, n_action_steps, training_seed = "frozen", "keyframe", 32, None

    def begin(self, world, scenario):
        pass

    def act(self, observation: Observation) -> np.ndarray:
        return np.tile(observation.state, (32, 1))


def test_expert_strikes_are_clean_and_heard_in_tune(world_config, teleop_config, ablation_scenarios):
    for s in ablation_scenarios:
        row, audio, events = run_trial(world_config, teleop_config, s, ExpertController(teleop_config))
        assert row.success and row.label == "none" and row.acc_t > 0.95, row
        assert row.heard_notes[0] == s.target_note and abs(row.timing_error_s) < 0.1
        assert row.first_contact_s <= 0.006  # a strike that rebounds, far below a push (max_dwell_s)
        assert audio.dtype == np.float32 and any(e.kind == "strike" for e in events)


def test_a_controller_that_never_moves_fails_with_a_semantic_label(world_config, teleop_config, ablation_scenarios):
    row, _, _ = run_trial(world_config, teleop_config, ablation_scenarios[0], Frozen())
    assert not row.success and row.reason == "no_contact" and row.label == "E_sem"
    assert row.acc_a == 0.0 and row.acc_t == 0.0 and row.realised_mode == "no_contact" and row.calls == 1


def test_striking_the_neighbouring_tube_is_a_localisation_error(world_config, teleop_config, ablation_scenarios):
    s = ablation_scenarios[0]
    neighbour = s.target_tube + 1 if s.target_tube + 1 < len(s.notes) else s.target_tube - 1
    wrong = dataclasses.replace(s, target_tube=neighbour)  # the expert plays the neighbour; the trial is judged against s
    expert = ExpertController(teleop_config)

    class PlaysNeighbour:
        name, mode, n_action_steps, training_seed = "neighbour", "keyframe", 32, None

        def begin(self, world, scenario):
            expert.begin(world, wrong)

        def act(self, observation):
            return expert.act(observation)

    row, _, _ = run_trial(world_config, teleop_config, s, PlaysNeighbour())
    assert row.reason == "wrong_tube_first" and row.label == "E_vis" and row.acc_t < 0.5


def test_error_labels_follow_their_definitions():
    def outcome(reason, first, arm="left"):
        return StrikeOutcome(reason == "ok", reason, first, arm, 0.01, 0.7)

    assert error_label(outcome("ok", 3), 3, "left", 0.0) == "none"
    assert error_label(outcome("too_weak", 3), 3, "left", 0.0) == "E_exec"
    assert error_label(outcome("wrong_tube_first", 4), 3, "left", 0.0) == "E_vis"
    assert error_label(outcome("wrong_tube_first", 6), 3, "left", 0.0) == "E_sem"
    assert error_label(outcome("ok", 3, "right"), 3, "left", 0.0) == "none"
    assert error_label(outcome("too_hard", 3, "right"), 3, "left", 0.0) == "E_sem"
    assert error_label(outcome("no_contact", -1, ""), 3, "left", 0.03) == "E_vis"
    assert error_label(outcome("no_contact", -1, ""), 3, "left", 0.3) == "E_sem"


@pytest.mark.parametrize("mode", ["front", "swing_left", "swing_right", "high", "low", "tap"])
def test_realised_strike_modes_are_recognised_from_expert_strikes(world_config, teleop_config, ablation_scenarios, mode):
    teleop = dataclasses.replace(teleop_config, modes=(mode,))
    hits = 0
    tried = 0
    for s in ablation_scenarios:
        with ChimeWorld(world_config, s.scene) as world:
            world.reset(home_pose(teleop))
            operator = ScriptedOperator(world, teleop, np.random.default_rng(0))
            if operator.plan_strike(s.target_tube, s.hand, mode, s.velocity) is None:
                continue
            from pipeline.music.plan import Note, NotePlan

            commands = operator.perform(
                NotePlan((Note(s.target_note, 0, 1, s.velocity, s.hand),), s.tempo_bpm, "4/4", s.onset_s), n_steps=32
            ).commands
            tracker = _Tracker(world, s.hand)
            tracker.record()
            for q in commands:
                world.step(q)
                tracker.record()
            first = min((e for e in world.events() if e.kind == "strike"), key=lambda e: e.t_start_s)
            yaw = travel_yaw_deg(tracker.travel(first.arm, first.t_start_s, 0.05), world.rack_rotation())
            tried += 1
            hits += classify_mode(yaw, first.contact_fraction, first.approach_speed_mps) == mode
    assert tried >= 2 and hits >= tried - 1, (mode, hits, tried)


def test_checkpoint_controller_runs_a_trial_and_rejects_a_mismatched_variant(
    world_config, teleop_config, ablation_scenarios, tiny_checkpoint, tmp_path, monkeypatch
):
    import tempfile

    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    controller = PolicyController(tiny_checkpoint)
    assert list((tmp_path / "tmp").iterdir()) == [] and tempfile.tempdir == str(
        tmp_path / "tmp"
    )  # LeRobot's config temp file is not left behind
    assert controller.name == "gmp" and controller.mode == "keyframe" and controller.action_space == "strike" and controller.horizon == 32
    row, _, _ = run_trial(world_config, teleop_config, ablation_scenarios[0], controller)
    assert row.controller == "gmp" and row.calls == 1 and row.first_call_latency_s > 0
    with pytest.raises(CheckpointError, match="needs a 'diffusion' checkpoint"):
        PolicyController(tiny_checkpoint, "diffusion_ddim10")
    mode = PolicyController(tiny_checkpoint, "gmp_mode")  # the same weights, acting on the most likely component
    assert mode.name == "gmp_mode" and mode.policy.config.inference == "mode" and controller.policy.config.inference == "mean"
    with pytest.raises(CheckpointError, match="copolicy_policy.json"):
        (tmp_path / "m").mkdir()
        for name in ("config.json", "model.safetensors"):
            (tmp_path / "m" / name).write_text("{}")
        PolicyController(tmp_path / "m")


class FrameRecorder(Frozen):
    """Holds the pose and keeps every frame it was shown."""

    name, mode, n_action_steps = "recorder", "chunk", 8

    def __init__(self):
        self.frames = []

    def act(self, observation: Observation) -> np.ndarray:
        self.frames.append(observation.frame)
        return np.tile(observation.state, (8, 1))


def test_a_shared_renderer_gives_the_same_frames_and_trials(world_config, teleop_config, ablation_scenarios):
    import json

    from pipeline.sim.render import SharedRenderer

    s0 = ablation_scenarios[0]
    template = ChimeWorld(world_config, s0.scene, s0.distractors).model
    timing = ("first_call_latency_s", "total_call_latency_s")
    with SharedRenderer(template, world_config.camera.height, world_config.camera.width) as renderer:
        for s in ablation_scenarios[:2]:
            own, shared = FrameRecorder(), FrameRecorder()
            own_row, own_audio, _ = run_trial(world_config, teleop_config, s, own)
            shared_row, shared_audio, _ = run_trial(world_config, teleop_config, s, shared, renderer=renderer)
            assert len(own.frames) == 4 and all(np.array_equal(a, b) for a, b in zip(own.frames, shared.frames))
            assert json.dumps({k: v for k, v in own_row.to_dict().items() if k not in timing}, sort_keys=True, default=str) == json.dumps(
                {k: v for k, v in shared_row.to_dict().items() if k not in timing}, sort_keys=True, default=str
            )
            assert np.array_equal(own_audio, shared_audio)
