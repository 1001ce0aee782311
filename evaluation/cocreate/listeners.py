"""Computational listeners: a documented PROXY for the paper's panel of 10 expert chime players.

A listener gets what a human rater gets: the clip's audio and the session brief (kind, the
human's seed and intended style, tempo, when the robot starts). It transcribes the audio with
the project's note recogniser, removes the human part it was told about (notes within 80 ms and
on the same pitch as a briefed human note), and scores the robot's part from features in [0, 1]:

  style_match  closeness of (note density, mean leap, register, contour slope, syncopation) to the
               intended style's targets (the style descriptors of `pipeline.planner.variation`,
               which the planner also optimises: a known bias of this proxy)
  novelty      peaked at a normalised edit distance of 0.5 between the seed and the response
  related      contour relation to the seed (identity/inversion/retrograde LCS ratio)
  key_fit      share of heard pitches in the seed's key
  smoothness   melodic interval weights (scale steps)
  steadiness   1 - median |onset - nearest 16th-note grid line| / half a grid step
  fullness     min(1, heard robot notes per bar / 2)
  interleave   share of robot onsets not within 80 ms of a human onset (concerto)
  consonance   share of robot notes consonant (unison, 3rd, 5th, 6th, octave) with the human note sounding (concerto)

Axis score = bias + 100 * sum_i w_i f_i + noise, clipped to [0, 100]. Each listener draws its own
weights (Dirichlet around AXIS_WEIGHTS, concentration 20), bias ~ N(0, 6) points and noise sd
~ U(4, 10) points from the panel seed; every draw is written to the study's panel.json.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from pipeline.music.instrument import Instrument
from pipeline.music.pitch import note_to_midi
from pipeline.music.transcribe import transcribe
from pipeline.planner.parsers import estimate_key
from pipeline.planner.variation import FEATURE_SCALES, MELODIC_WEIGHT, STYLE_TARGETS, _edit_distance, motif_similarity

AXES_BY_KIND = {"semantic": ("intent", "novelty", "coherence"), "concerto": ("complementarity", "novelty", "coherence")}
AXIS_WEIGHTS = {
    "intent": {"style_match": 0.6, "fullness": 0.2, "steadiness": 0.2},
    "novelty": {"novelty": 0.6, "related": 0.2, "fullness": 0.2},
    "coherence": {"key_fit": 0.35, "smoothness": 0.25, "steadiness": 0.25, "related": 0.15},
    "complementarity": {"interleave": 0.3, "consonance": 0.3, "steadiness": 0.2, "fullness": 0.2},
}
HUMAN_MATCH_S = 0.08
CONSONANT = {0, 3, 4, 7, 8, 9}  # semitones mod 12


@dataclass(frozen=True)
class Brief:
    """What a listener is told about a clip (never the policy or planner)."""

    kind: str
    intended_style: str
    seed_notes: tuple[str, ...]
    tempo_bpm: float
    meter_beats: float  # beats per bar
    response_start_s: float  # the robot's part starts here
    human_notes: tuple[str, ...]  # the whole human part, with its onsets
    human_onsets_s: tuple[float, ...]
    instrument: tuple[str, ...]
    instrument_hz: tuple[float, ...]


def robot_part(audio: np.ndarray, sample_rate: int, brief: Brief) -> list[tuple[float, str]]:
    """(onset s, note) heard after the response start, the briefed human notes removed."""
    heard = transcribe(audio, sample_rate, brief.tempo_bpm, Instrument(brief.instrument, brief.instrument_hz))
    human = list(zip(brief.human_onsets_s, brief.human_notes))
    out = []
    for n in heard:
        if n.onset_s < brief.response_start_s - HUMAN_MATCH_S:
            continue
        if any(abs(n.onset_s - t) <= HUMAN_MATCH_S and n.note == h for t, h in human):
            continue
        out.append((n.onset_s, n.note))
    return out


def features(robot: list[tuple[float, str]], brief: Brief) -> dict[str, float]:
    beat_s = 60.0 / brief.tempo_bpm
    names = [n for _, n in robot]
    steps = [brief.instrument.index(n) for n in names]
    seed_steps = [brief.instrument.index(n) for n in brief.seed_notes if n in brief.instrument]
    span_beats = 2 * brief.meter_beats
    if not robot:
        zero = dict.fromkeys(("style_match", "novelty", "related", "key_fit", "smoothness", "steadiness", "fullness", "interleave", "consonance"), 0.0)
        return zero
    beats = [(t - brief.response_start_s) / beat_s for t, _ in robot]
    leaps = np.abs(np.diff(steps)) if len(steps) > 1 else np.zeros(1)
    slope = float(np.polyfit(np.arange(len(steps)), steps, 1)[0]) if len(steps) > 1 else 0.0
    synco = float(np.mean([abs(b - round(b)) > 0.15 for b in beats]))
    observed = (len(steps) / span_beats, float(leaps.mean()), float(np.mean(steps)) / max(len(brief.instrument) - 1, 1), slope, synco)
    target = STYLE_TARGETS[brief.intended_style]
    style_match = 1.0 - float(np.mean([min(1.0, abs(a - b) / s) for a, b, s in zip(observed, target, FEATURE_SCALES)]))
    d = _edit_distance(tuple(seed_steps), tuple(steps[: len(seed_steps)]))
    key = estimate_key(brief.seed_notes)
    tonic = note_to_midi(key.split()[0] + "4") % 12
    scale = {(tonic + s) % 12 for s in ((0, 2, 4, 5, 7, 9, 11) if key.endswith("major") else (0, 2, 3, 5, 7, 8, 10))}
    grid = 0.25
    deviation = np.median([abs(b / grid - round(b / grid)) * grid for b in beats]) / (grid / 2)
    human = sorted(zip(brief.human_onsets_s, brief.human_notes))
    interleave = float(np.mean([all(abs(t - h) > HUMAN_MATCH_S for h, _ in human) for t, _ in robot])) if human else 1.0

    def sounding(t: float) -> str | None:
        before = [n for h, n in human if h <= t + HUMAN_MATCH_S]
        return before[-1] if before else None

    pairs = [(n, sounding(t)) for t, n in robot]
    pairs = [(a, b) for a, b in pairs if b is not None]
    consonance = float(np.mean([abs(note_to_midi(a) - note_to_midi(b)) % 12 in CONSONANT for a, b in pairs])) if pairs else 0.5
    return {
        "style_match": style_match,
        "novelty": float(max(0.0, 1.0 - abs(d - 0.5) / 0.5)),
        "related": float(motif_similarity(tuple(seed_steps), tuple(steps))),
        "key_fit": float(np.mean([note_to_midi(n) % 12 in scale for n in names])),
        "smoothness": float(np.mean([MELODIC_WEIGHT.get(min(abs(b - a), 6), 0.2) for a, b in zip(steps, steps[1:])])) if len(steps) > 1 else 0.5,
        "steadiness": float(max(0.0, 1.0 - deviation)),
        "fullness": float(min(1.0, len(steps) / 2.0 / (span_beats / brief.meter_beats))),
        "interleave": interleave,
        "consonance": consonance,
    }


@dataclass(frozen=True)
class Listener:
    rater_id: str
    weights: dict[str, dict[str, float]]  # axis -> feature -> weight (sums to 1)
    bias: float  # score points
    noise_sd: float  # score points

    def rate(self, feats: dict[str, float], kind: str, rng: np.random.Generator) -> dict[str, float]:
        return {axis: float(np.clip(self.bias + 100.0 * sum(w * feats[f] for f, w in self.weights[axis].items()) + rng.normal(0.0, self.noise_sd), 0.0, 100.0))
                for axis in AXES_BY_KIND[kind]}

    def to_dict(self) -> dict:
        return asdict(self)


def make_panel(n: int, seed: int) -> list[Listener]:
    rng = np.random.default_rng([seed, 2024])
    panel = []
    for i in range(n):
        weights = {}
        for axis, base in AXIS_WEIGHTS.items():
            draw = rng.dirichlet(20.0 * np.array(list(base.values())))
            weights[axis] = {f: float(w) for f, w in zip(base, draw)}
        panel.append(Listener(f"proxy-{i:02d}", weights, float(rng.normal(0.0, 6.0)), float(rng.uniform(4.0, 10.0))))
    return panel
