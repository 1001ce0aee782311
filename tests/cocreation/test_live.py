"""The live loop: beat arithmetic, the commit rules and one interaction end to end with the
scripted expert (and `copolicy live` writing its three files)."""

import dataclasses
import json

import numpy as np
import pytest

from cocreation.live import LiveConfig, SlowedController, run_live, synthesize_seed
from cocreation.perform import reachability
from cocreation.planner.parsers import UnanchoredParser
from evaluation.controllers import ExpertController
from pipeline.sim.scene import sample_scene

# The tests of the two live interactions share one worker: the module fixture renders them once (~15 s)
pytestmark = pytest.mark.xdist_group("live")


def test_the_beat_grid():
    config = LiveConfig(tempo_bpm=120.0, lead_in_s=0.5)
    assert config.beat_s == 0.5
    assert config.next_beat_after(2.5) == pytest.approx(3.0)  # a seed ending on a beat: the next one
    assert config.next_beat_after(2.7) == pytest.approx(3.0)
    assert config.beat_at_or_after(3.0) == pytest.approx(3.0) and config.beat_at_or_after(3.01) == pytest.approx(3.5)
    with pytest.raises(ValueError, match="commit"):
        LiveConfig(commit="later")
    with pytest.raises(ValueError, match="tempo_bpm"):
        LiveConfig(tempo_bpm=5)


def _clear_scene(world_config, rng):
    """A sampled scene with nothing occluded and no tube ringing at the start."""
    scene = sample_scene(world_config.rack, world_config.randomization, world_config.sound.detune_cents_max, rng)
    return dataclasses.replace(scene, occluded=(), vibrating=())


def _live(controller, instruction, notes, world_config, teleop_config, scene, config, audio_seed, seed):
    """`run_live` answering a synthesized seed of `notes` (one beat each) with the expert's reach."""
    audio, end_s, _ = synthesize_seed(notes, (1.0,) * len(notes), world_config, scene, config, np.random.default_rng(audio_seed))
    result = run_live(
        controller,
        UnanchoredParser(),
        instruction,
        audio,
        world_config.physics.audio_rate_hz,
        end_s,
        world_config,
        teleop_config,
        scene,
        reachability(world_config, scene, teleop_config),
        config,
        seed=seed,
    )
    return result, end_s


@pytest.fixture(scope="module")
def interaction(world_config, teleop_config):
    scene = _clear_scene(world_config, np.random.default_rng(np.random.SeedSequence([3, 7])))
    notes = ("C4", "E4", "G4", "C5" if "C5" in world_config.rack.notes else "B4")
    expert = ExpertController(teleop_config)
    return {
        rule: _live(
            expert, "play something happy and bright back to me", notes, world_config, teleop_config, scene, LiveConfig(commit=rule), 1, 3
        )
        for rule in ("anticipate", "end")
    }


def test_the_timeline_is_consistent(interaction, teleop_config):
    for rule, (result, end_s) in interaction.items():
        t = result.timeline
        assert t["seed_end_s"] == pytest.approx(end_s) and t["commit_rule"] == rule
        assert t["commit_s"] <= end_s + 0.05 + 1e-9 and t["ready_s"] >= t["commit_s"]
        assert t["first_planned_s"] >= t["target_beat_s"] - 1e-9
        if rule == "anticipate" and t["commit_planned_s"] >= 1.5:  # two seed notes have sounded: no wait for the first
            assert (
                t["commit_planned_s"] - t["chunk_s"] - 1e-9 <= t["commit_s"] <= t["commit_planned_s"] + 1e-9
            )  # the last chunk by the deadline
        for note in t["notes"]:
            assert (
                teleop_config.demo_contact_s[0] - 1e-9
                <= note["planned_s"] - note["command_s"] - t["sound_check_lag_s"]
                <= teleop_config.demo_contact_s[1] + 1e-9
                or note["note"] > 0
            )
            if note["contact_s"] is not None:
                assert note["timing_error_s"] == pytest.approx(note["contact_s"] - note["planned_s"])
                assert note["contact_s"] > note["start_s"]
            # one call at a time, issued ahead of its motion; the motion waits for its command time and its call
            assert note["start_s"] == pytest.approx(max(note["command_s"], note["call_s"] + note["call_latency_s"]))
            assert note["call_s"] >= t["ready_s"] - 1e-9
        for before, after in zip(t["notes"], t["notes"][1:]):
            assert after["call_s"] >= before["call_s"] + before["call_latency_s"] - 1e-9
        assert t["latency_s"] == pytest.approx(t["notes"][0]["contact_s"] - end_s)
        assert len(result.audio) >= int(end_s * result.sample_rate) and np.isfinite(result.audio).all()


def test_the_expert_strikes_in_time(interaction):
    for result, _ in interaction.values():
        t = result.timeline
        assert t["notes_struck"] == len(t["notes"]) >= 2
        # The call is issued ahead by the sound check's latency; a call slower than that (a loaded
        # machine) starts the motion late, so the error beyond that late start is the strike's.
        beyond_late_start = [
            abs(n["timing_error_s"] - (n["start_s"] - n["command_s"])) for n in t["notes"] if n["timing_error_s"] is not None
        ]
        assert max(beyond_late_start) < 0.075, t["notes"]
        assert [p for p, *_ in result.robot_notes] == [n["struck"] for n in t["notes"] if n["struck"]]


def test_anticipation_commits_earlier_and_answers_sooner(interaction):
    early, late = interaction["anticipate"][0].timeline, interaction["end"][0].timeline
    assert early["commit_s"] < late["commit_s"] == pytest.approx(late["seed_end_s"], abs=0.05)
    assert early["first_planned_s"] <= late["first_planned_s"]
    assert late["seed_notes_missed_by_commit"] == 0


def test_a_commit_planned_before_the_first_note_waits_until_one_is_heard(world_config, teleop_config):
    scene = _clear_scene(world_config, np.random.default_rng(5))
    config = LiveConfig(commit="anticipate", commit_margin_s=5.0)  # a margin a slow machine might measure
    result, end_s = _live(
        ExpertController(teleop_config), "answer me", ("C4", "E4", "G4"), world_config, teleop_config, scene, config, 4, 1
    )
    t = result.timeline
    assert t["commit_planned_s"] < config.lead_in_s  # before the first note's onset
    assert config.lead_in_s < t["commit_s"] < end_s and t["seed_notes_heard_at_commit"][:1] == ["C4"]
    assert t["seed_notes_missed_by_commit"] >= 1 and t["ready_s"] >= t["commit_s"]


def test_a_slow_policy_is_called_ahead_by_its_measured_latency(world_config, teleop_config):
    scene = _clear_scene(world_config, np.random.default_rng(6))
    slow = SlowedController(ExpertController(teleop_config), 0.4)
    t = _live(slow, "echo me", ("C4", "E4", "G4"), world_config, teleop_config, scene, LiveConfig(commit="end"), 2, 2)[0].timeline
    assert t["policy_call_estimate_ms"] >= 400 and len(t["notes"]) >= 2
    first = t["notes"][0]
    assert first["call_s"] == pytest.approx(first["command_s"] - t["policy_call_estimate_ms"] / 1e3)  # the call goes out 0.4 s early
    assert first["start_s"] - first["command_s"] < 0.1 and abs(first["timing_error_s"]) < 0.1  # so the first note is not 0.4 s late
    for before, after in zip(t["notes"], t["notes"][1:]):  # a later call may queue behind the one before it
        assert after["call_s"] >= before["call_s"] + before["call_latency_s"] - 1e-9


def test_live_cli_writes_audio_midi_and_timeline(tmp_path, capsys):
    import pretty_midi
    import soundfile as sf

    from copolicy.cli import main

    code = main(
        [
            "live",
            "--seed-notes",
            "C4,E4,G4:2",
            "--instruction",
            "answer me calmly",
            "--planner",
            "unanchored",
            "--commit",
            "end",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0, capsys.readouterr().err
    summary = capsys.readouterr().out.strip().splitlines()[-1]
    assert summary.startswith("live: expert, 120 BPM, commit end") and "seed end -> first robot onset" in summary
    timeline = json.loads((tmp_path / "timeline.json").read_text())
    audio, rate = sf.read(tmp_path / "heard.wav")
    assert rate == 22050 and len(audio) / rate > timeline["seed_end_s"]
    midi = pretty_midi.PrettyMIDI(str(tmp_path / "interaction.mid"))
    assert [i.name for i in midi.instruments] == ["human", "robot"]
    assert len(midi.instruments[1].notes) == sum(n["struck"] is not None for n in timeline["notes"])
    assert main(["live", "--seed-notes", "C4", "--instruction", "x", "--policy", "gmp", "--out", str(tmp_path / "b")]) == 2
    assert "needs --checkpoint" in capsys.readouterr().err


def test_live_cli_streams_a_seed_from_audio(tmp_path, capsys, world_config):
    import soundfile as sf

    from cocreation.live import LiveConfig
    from copolicy.cli import main

    scene = sample_scene(world_config.rack, world_config.randomization, world_config.sound.detune_cents_max, np.random.default_rng(0))
    audio, _, _ = synthesize_seed(
        ("E4", "G4", "E4"),
        (1.0, 1.0, 2.0),
        world_config,
        dataclasses.replace(scene, occluded=(), vibrating=()),
        LiveConfig(),
        np.random.default_rng(2),
    )
    sf.write(tmp_path / "seed.wav", audio, world_config.physics.audio_rate_hz)
    assert (
        main(
            [
                "live",
                "--seed-audio",
                str(tmp_path / "seed.wav"),
                "--seed-beats",
                "4",
                "--instruction",
                "echo me",
                "--planner",
                "unanchored",
                "--out",
                str(tmp_path / "o"),
            ]
        )
        == 0
    ), capsys.readouterr().err
    timeline = json.loads((tmp_path / "o" / "timeline.json").read_text())
    assert timeline["seed_end_s"] == pytest.approx(0.5 + 4 * 0.5) and timeline["commit_rule"] == "anticipate"
    assert timeline["seed_notes_heard_in_all"][:2] == ["E4", "G4"]
    assert (
        main(["live", "--seed-audio", str(tmp_path / "seed.wav"), "--seed-beats", "40", "--instruction", "x", "--out", str(tmp_path / "p")])
        == 2
    )
    assert "after the file's" in capsys.readouterr().err
