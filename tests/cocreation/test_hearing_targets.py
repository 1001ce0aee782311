"""The ringing-subtraction recogniser (`listeners.STRIKE_HEARING`) hears every strike: recall per context (free, re-strike, collision, unison) and the
notes heard that nobody struck, on clips whose every strike is known. Two sources: the simulator's
own synthesis of the default sessions' plans, performed with the policies' lag
(`cocreation.hearing_bench`), and an independent chime synthesizer
(`tests/cocreation/chime_synth.py`). Targets (E-053): recall >= 0.95 on free notes and on
re-strikes, >= 0.90 over every note; heard-not-struck <= 1 % of the notes struck."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cocreation.hearing import CONTEXTS, heard_by_context, heard_not_struck, hearing_table
from cocreation.hearing_bench import hearing, performed_plan
from cocreation.listeners import STRIKE_HEARING, Brief, robot_part
from pipeline.music.instrument import Instrument
from pipeline.sim.config import DIATONIC7
from tests.cocreation import chime_synth

TEMPO = 100.0
BEAT = 60.0 / TEMPO


def assert_targets(row: dict) -> None:
    recall = {c: row[c][0] / row[c][1] for c in CONTEXTS if row[c][1]}
    assert recall["free"] >= 0.95 and recall["re-strike"] >= 0.95, row
    assert row["recall"] >= 0.90, row
    assert row["heard_not_struck"] <= 0.01 * row["struck"], row


@pytest.fixture(scope="module")
def default_session_clips():
    from cocreation.sessions import load_sessions
    from cocreation.study import brief_of, plan_sessions
    from copolicy.params import load_params

    params = load_params(None)
    planned = plan_sessions(load_sessions("default"), params.world, params.teleop, ("unanchored",), Path("unused"), params.anchors)
    return [
        performed_plan(p, brief_of(p, params.world), params.world, np.random.default_rng([p.index, r]), f"{p.session.id}/{r}")
        for p in planned
        for r in range(2)
    ]


@pytest.mark.heavy
def test_the_simulators_renders_of_the_default_sessions_are_heard_in_every_context(default_session_clips):
    row = hearing(default_session_clips, lambda a, sr, b: robot_part(a, sr, b, hearing=STRIKE_HEARING))
    assert all(row[c][1] > 0 for c in CONTEXTS), row  # every context occurs
    assert_targets(row)


def _independent_clip(rng: np.random.Generator) -> tuple[np.ndarray, Brief, Instrument, list, list]:
    """A human line and a robot answer with each context drawn on purpose, rendered by the independent synthesizer."""
    rack = chime_synth.chime_rack(Instrument.nominal(DIATONIC7).fundamentals_hz, rng)
    notes = DIATONIC7
    seed = [str(rng.choice(notes)) for _ in range(4)]
    human = [(0.5 + i * BEAT, n) for i, n in enumerate(seed)]  # the seed, then the line again under the answer
    start = 0.5 + 4 * BEAT
    human += [(start + i * 2 * BEAT, seed[i % 4]) for i in range(4)]
    robot = []
    t = start + 0.02
    for _ in range(10):
        context = rng.choice(["free", "re-strike", "unison", "collision"])
        sounding = [(u, n) for u, n in robot + human if 0.2 < t - u < 0.95]
        beside = [(u, n) for u, n in human if 0.0 <= u - t < 0.6]
        if context == "re-strike" and sounding:
            note = sounding[int(rng.integers(len(sounding)))][1]
        elif context in ("unison", "collision") and beside:
            u, h = beside[0]
            t = u + float(rng.uniform(0.04, 0.11))
            note = h if context == "unison" else str(rng.choice([n for n in notes if n != h]))
        else:
            recent = {n for u, n in robot + human if t - u < 1.2}
            note = str(rng.choice([n for n in notes if n not in recent] or list(notes)))
        robot.append((t, note))
        t += float(rng.choice([0.5, 1.0])) * BEAT + float(rng.uniform(0.0, 0.08))
    strikes = [(u, notes.index(n), float(rng.uniform(0.35, 0.5))) for u, n in human]
    strikes += [(u, notes.index(n), float(rng.uniform(0.3, 0.72))) for u, n in robot]
    audio = chime_synth.render(strikes, rack, max(u for u, _ in robot + human) + 1.0, rng)
    brief = Brief(
        "concerto",
        "calm",
        tuple(seed),
        (1.0,) * 4,
        TEMPO,
        4.0,
        start,
        tuple(n for _, n in human),
        tuple(u for u, _ in human),
        notes,
        tuple(float(f) for f in rack.fundamentals_hz),
    )
    measured = Instrument(notes, brief.instrument_hz, rack.mean_ratios)  # the rack as a listener would measure it
    return audio, brief, measured, robot, human


@pytest.mark.heavy
def test_an_independent_synthesizers_clips_are_heard_in_every_context():
    rng = np.random.default_rng(2026)
    clips = []
    for _ in range(12):
        audio, brief, instrument, robot, human = _independent_clip(rng)
        heard = robot_part(audio, chime_synth.SAMPLE_RATE, brief, instrument, STRIKE_HEARING)
        clips.append(("independent", heard_by_context(robot, heard, human), heard_not_struck(heard, robot)))
    (row,) = hearing_table(clips)
    assert all(row[c][1] >= 10 for c in CONTEXTS), row
    assert_targets(row)


def test_a_robot_note_in_unison_with_the_human_is_the_robots_when_heard_as_its_own_onset():
    rng = np.random.default_rng(4)
    rack = chime_synth.chime_rack(Instrument.nominal(DIATONIC7).fundamentals_hz, rng)
    audio = chime_synth.render([(0.5, 4, 0.45), (0.58, 4, 0.6)], rack, 1.6, rng)  # the human's G4, the robot's G4 80 ms later
    instrument = Instrument(DIATONIC7, tuple(float(f) for f in rack.fundamentals_hz), rack.mean_ratios)
    brief = Brief("concerto", "calm", ("G4",), (1.0,), TEMPO, 4.0, 0.4, ("G4",), (0.5,), DIATONIC7, instrument.fundamentals_hz)
    heard = robot_part(audio, chime_synth.SAMPLE_RATE, brief, instrument, STRIKE_HEARING)
    assert [n for _, n in heard] == ["G4"] and abs(heard[0][0] - 0.58) < 0.03
    alone = chime_synth.render([(0.5, 4, 0.45)], rack, 1.6, rng)
    assert robot_part(alone, chime_synth.SAMPLE_RATE, brief, instrument, STRIKE_HEARING) == []  # the human's own note is the human's
