"""Computational listeners: a documented PROXY for the paper's panel of 10 expert chime players.

A listener gets what a human rater gets: the clip's audio and the session brief (kind, the
human's seed with its rhythm and intended style, tempo, when the robot starts). It hears the
audio with the panel's note recogniser (`PANEL_HEARING`: ringing subtraction, which hears every
strike, re-strikes of a ringing tube included, E-053; the panel moved to it with the
chance-corrected novelty of E-060, which keeps a random scatter in its band on complete hearing;
the energy-gain recogniser that Acc_t uses is measured beside it), removes the human part it was
told about (each briefed human note takes the heard note of its pitch nearest to it within
80 ms), and scores the robot's part from the features of `cocreation.features` (each in [0, 1]).

Axis score = p * bias + 100 * g * sum_i w_i f_i + noise, clipped to [0, 100], where p = fullness
(a listener who hears no robot note has nothing to be lenient or harsh about) and g is the answer
gate: GATE_FLOOR + (1 - GATE_FLOOR) * min(1, variety / 0.5) * min(1, novelty / 0.6) *
min(1, overlap / 0.45). A listener first asks whether it hears an answer at all: varied pitches
(not a drone) built from the seed's pitch material (overlap: a random scatter over the rack shares
less of it), related to the seed but not a replay of it (novelty). A drone, a scatter or a
playback is not rescued by being in key, steady or full. Known limit: relation is judged at pitch
level, so the seed restated a step higher (a sequence: new pitches, the seed's intervals) passes
the gate only through the pitches it shares; a restatement term was tried and dropped (docs/study.md,
*Listener validity*: on the diatonic rack the `wrong_key` control is often such a restatement). Each listener draws
its own weights (Dirichlet around AXIS_WEIGHTS, concentration 20), bias ~ N(0, 6) points and
noise sd ~ U(4, 10) points from the panel seed; every draw is written to the study's panel.json.
AXIS_WEIGHTS and the gate were chosen on the validity controls (`cocreation.controls`) of
the default and held-out sessions (2026-12-16; docs/study.md, *Listener validity*), confirmed on the
untouched check and check2 sessions, and are checked on every study (`cocreation.validity`); the
move to ringing subtraction and the novelty feature's chance correction likewise (E-060).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from cocreation.features import HUMAN_MATCH_S
from pipeline.music.instrument import Instrument
from pipeline.music.strike_hearing import StrikeHearingConfig, hear_strikes
from pipeline.music.transcribe import TranscribedNote, TranscriberConfig, transcribe

AXES_BY_KIND = {"semantic": ("intent", "novelty", "coherence"), "concerto": ("complementarity", "novelty", "coherence")}
AXIS_WEIGHTS = {
    "intent": {"style_match": 0.1, "novelty": 0.2, "motif": 0.1, "timing": 0.3, "rhythm": 0.2, "tonal": 0.1},
    "novelty": {"novelty": 0.85, "variety": 0.15},
    "coherence": {"novelty": 0.25, "tonal": 0.2, "cadence": 0.2, "timing": 0.2, "rhythm": 0.1, "key_fit": 0.05},
    "complementarity": {"consonance": 0.25, "novelty": 0.15, "motif": 0.1, "timing": 0.25, "rhythm": 0.15, "interleave": 0.1},
}
GATE_FLOOR = 0.25
GATE_VARIETY, GATE_NOVELTY, GATE_OVERLAP = 0.5, 0.6, 0.45  # the gate's factors are full at these feature values
HEARING = TranscriberConfig(max_notes_per_onset=2, chord_ratio=0.15)  # a listener hears the robot's note under a simultaneous human note
EARLY_S = 0.2  # a robot note this much before the announced response start is still heard as the response


@dataclass(frozen=True)
class Brief:
    """What a listener is told about a clip (never the policy or planner)."""

    kind: str
    intended_style: str
    seed_notes: tuple[str, ...]
    seed_beats: tuple[float, ...]  # the seed's durations, beats
    tempo_bpm: float
    meter_beats: float  # beats per bar
    response_start_s: float  # the robot's part starts here
    human_notes: tuple[str, ...]  # the whole human part, with its onsets
    human_onsets_s: tuple[float, ...]
    instrument: tuple[str, ...]
    instrument_hz: tuple[float, ...]


def _energy_gain_recogniser(audio: np.ndarray, sample_rate: int, tempo_bpm: float, instrument: Instrument) -> list[TranscribedNote]:
    return transcribe(audio, sample_rate, tempo_bpm, instrument, HEARING)


def _strike_recogniser(audio: np.ndarray, sample_rate: int, tempo_bpm: float, instrument: Instrument) -> list[TranscribedNote]:
    return hear_strikes(audio, sample_rate, tempo_bpm, instrument, STRIKE_HEARING_CONFIG)


@dataclass(frozen=True)
class Hearing:
    """How a listener hears a clip: its note recogniser (audio, Hz, BPM, instrument -> notes) and
    how a briefed human note is told from the robot's: `one_each` (each human note takes the one
    heard note of its pitch nearest to it within `HUMAN_MATCH_S`, so a robot note in unison heard
    as its own onset stays the robot's) or every heard note of that pitch within `HUMAN_MATCH_S`.
    A study writes its hearing table under `summary_key`."""

    name: str
    recognise: Callable[[np.ndarray, int, float, Instrument], list[TranscribedNote]]
    one_each: bool
    summary_key: str


STRIKE_HEARING_CONFIG = StrikeHearingConfig(max_notes_per_onset=2)
ENERGY_GAIN_HEARING = Hearing("energy gain (E-049; reported beside)", _energy_gain_recogniser, one_each=False, summary_key="hearing")
STRIKE_HEARING = Hearing(
    "ringing subtraction (the panel's and Acc_t's; E-053, E-060, E-061)", _strike_recogniser, one_each=True, summary_key="hearing_strikes"
)
PANEL_HEARING = STRIKE_HEARING
HEARINGS = (ENERGY_GAIN_HEARING, STRIKE_HEARING)


def robot_part(
    audio: np.ndarray, sample_rate: int, brief: Brief, instrument: Instrument | None = None, hearing: Hearing = PANEL_HEARING
) -> list[tuple[float, str]]:
    """(onset s, note) heard after the response start by `hearing`, the briefed human notes
    removed. `instrument` (default: the brief's tubes with the chime's partial ratios) is what
    the listener knows of the instrument."""
    heard = hearing.recognise(audio, sample_rate, brief.tempo_bpm, instrument or Instrument(brief.instrument, brief.instrument_hz))
    human = list(zip(brief.human_onsets_s, brief.human_notes, strict=True))
    if hearing.one_each:
        taken: set[int] = set()
        for t, h in human:
            mine = [i for i, n in enumerate(heard) if i not in taken and n.note == h and abs(n.onset_s - t) <= HUMAN_MATCH_S]
            if mine:
                taken.add(min(mine, key=lambda i: abs(heard[i].onset_s - t)))
    else:
        taken = {i for i, n in enumerate(heard) if any(abs(n.onset_s - t) <= HUMAN_MATCH_S and n.note == h for t, h in human)}
    return [(n.onset_s, n.note) for i, n in enumerate(heard) if i not in taken and n.onset_s >= brief.response_start_s - EARLY_S]


def answer_gate(feats: dict[str, float]) -> float:
    """g in [GATE_FLOOR, 1]: is an answer heard at all (see the module doc)."""
    factors = (feats["variety"] / GATE_VARIETY, feats["novelty"] / GATE_NOVELTY, feats["overlap"] / GATE_OVERLAP)
    return GATE_FLOOR + (1.0 - GATE_FLOOR) * float(np.prod([min(1.0, f) for f in factors]))


@dataclass(frozen=True)
class Listener:
    """A computational rater (a proxy for the paper's expert panel): per-axis feature weights, a bias and rating
    noise (score points)."""

    rater_id: str
    weights: dict[str, dict[str, float]]  # axis -> feature -> weight (sums to 1)
    bias: float  # score points
    noise_sd: float  # score points

    def rate(self, feats: dict[str, float], kind: str, rng: np.random.Generator) -> dict[str, float]:
        """Axis -> score in [0, 100] for a clip with features `feats` (`cocreation.features`)."""
        gate = answer_gate(feats)
        return {
            axis: float(
                np.clip(
                    feats["fullness"] * self.bias
                    + 100.0 * gate * sum(w * feats[f] for f, w in self.weights[axis].items())
                    + rng.normal(0.0, self.noise_sd),
                    0.0,
                    100.0,
                )
            )
            for axis in AXES_BY_KIND[kind]
        }

    def to_dict(self) -> dict:
        """The listener as JSON values."""
        return asdict(self)


def make_panel(n: int, seed: int) -> list[Listener]:
    """`n` proxy listeners drawn from `seed`: each axis's weights around the shared `AXIS_WEIGHTS`, a bias and a
    noise level of their own."""
    rng = np.random.default_rng([seed, 2024])
    panel = []
    for i in range(n):
        weights = {}
        for axis, base in AXIS_WEIGHTS.items():
            draw = rng.dirichlet(20.0 * np.array(list(base.values())))
            weights[axis] = {f: float(w) for f, w in zip(base, draw)}
        panel.append(Listener(f"proxy-{i:02d}", weights, float(rng.normal(0.0, 6.0)), float(rng.uniform(4.0, 10.0))))
    return panel
