"""The computational panel ranks reference performances of known quality as a listener must."""

import dataclasses

import numpy as np
import pytest

from cocreation.config import CONTROLS, CocreateConfig
from cocreation.controls import control_notes
from cocreation.validity import BANDS, MIDDLE, Check, ControlCell, checks
from pipeline.music.plan import Note, NotePlan
from tests.helpers import cocreate_on_small_bank

RACK = ("C4", "D4", "E4", "F4", "G4", "A4", "B4")


def _response():
    notes = tuple(Note(p, float(b)) for p, b in zip(["E4", "G4", "A4", "G4", "E4", "D4", "E4", "C4"], range(8)))
    return NotePlan(notes, 120.0, "4/4", 0.5)


def test_controls_follow_their_definitions():
    response, rng = _response(), np.random.default_rng(0)
    seed, beats = ("C4", "E4", "G4", "E4"), (1.0, 1.0, 1.0, 1.0)
    planned = control_notes("planned_clean", response, seed, beats, RACK, rng)
    assert [c.pitch for c in planned] == [n.pitch for n in response.notes] and planned[0].onset_s == 0.5
    late = control_notes("off_beat", response, seed, beats, RACK, rng)
    assert np.allclose(np.abs([a.onset_s - b.onset_s for a, b in zip(late, planned)]), 0.15)
    wrong = control_notes("wrong_key", response, seed, beats, RACK, rng)
    assert all(abs(RACK.index(a.pitch) - RACK.index(b.pitch)) == 1 for a, b in zip(wrong, planned))  # C major seed: every tube is in key
    d_minor = control_notes("wrong_key", response, ("D4", "F4", "A4", "D4"), beats, RACK, rng)
    assert "B4" in [c.pitch for c in d_minor]  # B natural is outside D minor: taken where it is next to a planned note
    drone = control_notes("monotone", response, seed, beats, RACK, rng)
    assert len({c.pitch for c in drone}) == 1 and np.allclose(np.diff([c.onset_s for c in drone]), 0.5)
    flail = control_notes("flail", response, seed, beats, RACK, rng)
    assert len(flail) == len(planned) and min(np.diff([c.onset_s for c in flail])) >= 0.12
    assert [c.pitch for c in control_notes("echo", response, seed, beats, RACK, rng)] == list(seed)
    assert control_notes("silence", response, seed, beats, RACK, rng) == []
    with pytest.raises(ValueError, match="unknown validity control"):
        control_notes("loud", response, seed, beats, RACK, rng)
    with pytest.raises(ValueError, match="cocreate.controls"):
        CocreateConfig(controls=("loud",))


def test_checks_fail_when_the_order_breaks():
    def cell(c, g, m):
        return ControlCell(c, g, m, m - 2, m + 2, 80)

    good = {
        (c, g): cell(c, g, m)
        for g in ("answer", "coherence", "novelty")
        for c, m in zip(CONTROLS, (70, 50, 30, 25, 28, 40 if g != "novelty" else 5, 2))
    }
    assert all(c.passed for c in checks(good))
    swapped = dict(good)
    swapped[("flail", "answer")] = cell("flail", "answer", 55)  # a random scatter rated above the late performance
    failed = [c.name for c in checks(swapped) if not c.passed]
    assert "answer: off_beat > flail" in failed and "answer: flail <= 30" in failed


@pytest.mark.heavy
def test_the_panel_ranks_the_controls_on_the_default_and_held_out_sessions(world_config, teleop_config, small_bank, tmp_path):
    """The pipeline's configuration (params `cocreate.validity_sessions: [heldout]`): every check passes."""
    config = dataclasses.replace(CocreateConfig(), policies=(), workers=1, bootstrap=500, validity_sessions=("heldout",))
    summary = cocreate_on_small_bank(config, world_config, teleop_config, small_bank, tmp_path / "cc")
    validity = summary["validity"]
    results = [Check(**c) for c in validity["checks"]]
    assert len(results) == 2 * 7 + 5 + 3 * len(BANDS)
    assert [f"{c.name} ({c.detail})" for c in results if not c.passed] == []
    mean = {(c["control"], c["group"]): c["mean"] for c in validity["cells"]}
    for group in ("answer", "coherence"):
        assert mean[("planned_clean", group)] > mean[("off_beat", group)] > max(mean[(m, group)] for m in MIDDLE)
    assert all(c["n_ratings"] == 16 * 2 * 10 for c in validity["cells"])  # 8 study + 8 calibration sessions, both planners, 10 raters
    assert (tmp_path / "cc" / "validity_study" / "ratings.parquet").exists() and summary["validity_sessions"] == ["heldout"]


def test_calibration_sessions_must_not_repeat_the_study_sessions():
    with pytest.raises(ValueError, match="study's own session set"):
        CocreateConfig(sessions="heldout", validity_sessions=("heldout",))


def test_listeners_score_rates_any_clip_and_names_bad_input(world_config, tmp_path, capsys):
    import json

    import soundfile as sf

    from cocreation.controls import ControlNote, clean_strikes
    from copolicy.cli import main
    from pipeline.sim.audio import synthesize
    from pipeline.sim.scene import Scene, tube_frequencies_hz

    rack = world_config.rack.notes
    seed = [ControlNote(0.5 + 0.5 * k, n, 0.5) for k, n in enumerate(("C4", "E4", "G4", "E4"))]
    answer = [
        ControlNote(2.5 + 0.5 * k, n, 0.5) for k, n in enumerate(("C4", "D4", "G4", "A4", "F4", "E4", "D4", "C4"))
    ]  # the seed varied (two of its notes kept), then a cadence
    freqs = tube_frequencies_hz(world_config.rack, Scene.nominal(len(rack)))
    sr = world_config.physics.audio_rate_hz
    clips = {}
    for name, part in (("answer", answer), ("silent", [])):
        audio = synthesize(clean_strikes(seed + part, rack), freqs, (), 7.0, world_config.sound, sr, np.random.default_rng(0))
        clips[name] = tmp_path / f"{name}.wav"
        sf.write(clips[name], audio, sr)
    scores = {}
    for name, path in clips.items():
        args = ["listeners", "score", "--session", "sem-joyful", "--clip", str(path), "--tempo", "120", "--response-start", "2.5"]
        assert main(args) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["proxy"] is True and len(out["raters"]) == 10 and set(out["axes"]) == {"intent", "novelty", "coherence"}
        scores[name] = out
    heard = [h["note"] for h in scores["answer"]["heard"]]
    assert (
        heard[:6] == ["C4", "D4", "G4", "A4", "F4", "E4"] and len(heard) >= 7
    )  # the seed is removed as the human part (a re-struck ringing tube may go unheard)
    assert scores["silent"]["heard"] == [] and all(v <= 5 for v in scores["silent"]["axes"].values())
    assert all(scores["answer"]["axes"][a] > 40 + scores["silent"]["axes"][a] for a in ("intent", "coherence"))
    (tmp_path / "bad.wav").write_bytes(b"not audio")
    for argv, message in (
        (["--session", "nope", "--clip", str(clips["answer"])], "session 'nope' is not in"),
        (["--session", "sem-joyful", "--clip", str(tmp_path / "bad.wav")], "bad.wav: not a readable audio file"),
        (["--session", "sem-joyful", "--clip", str(clips["answer"]), "--response-start", "99"], "outside the clip"),
    ):
        full = ["listeners", "score", *argv] + ([] if "--response-start" in argv else ["--response-start", "2.5"]) + ["--tempo", "120"]
        assert main(full) == 2
        assert message in capsys.readouterr().err
