"""Validity controls: reference performances of known quality, heard by the same panel.

For every planned session the study also contains these robot parts, rendered as clean strikes
through the same synthesis as every other clip (the human part is the session's own):

  planned_clean  the planner's response played exactly
  off_beat       the planned notes, each moved early or late by `OFF_BEAT_S` (sign drawn per note)
  wrong_key      the planned rhythm with every note moved one tube up or down, onto a tube outside
                 the seed's key where the rack has one next to it (else one tube up; down at the top)
  flail          as many notes as planned, on random playable tubes at random times within the
                 response's span (at least `FLAIL_MIN_IOI_S` apart)
  monotone       as many notes as planned, all on the plan's most used tube, one per beat
  echo           the human's seed played back from the response start at the response tempo
  silence        the robot never plays

A listener must rank them planned_clean > off_beat > {flail, monotone, wrong_key} > silence on
intent / complementarity and coherence, and echo lowest on novelty (`cocreation.validity`).
Controls are performances, not policies: no physics is simulated for them.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from cocreation.config import CONTROLS
from cocreation.features import seed_key
from pipeline.music.pitch import note_to_midi
from pipeline.music.plan import NotePlan
from pipeline.sim.contacts import ContactEvent

CONTROL_PREFIX = "control:"  # condition policy field of a control clip: "control:<name>"
OFF_BEAT_S = 0.15
FLAIL_MIN_IOI_S = 0.12
CLEAN_IMPULSE_NS = 0.015  # a mezzo strike (velocity 0.5), in the audible band
STRIKE_S = 0.004


@dataclass(frozen=True)
class ControlNote:
    """One note of a rendered validity control: onset (s), pitch and velocity in [0, 1]."""

    onset_s: float
    pitch: str
    velocity: float  # 0..1, 0.5 = mezzo


def _planned(response: NotePlan) -> list[ControlNote]:
    return sorted((ControlNote(response.onset_s(n), n.pitch, n.velocity) for n in response.notes), key=lambda c: c.onset_s)


def _wrong_key(planned: list[ControlNote], available: tuple[str, ...], scale: set[int]) -> list[ControlNote]:
    tubes = sorted(available, key=note_to_midi)
    out = []
    for c in planned:
        i = tubes.index(c.pitch) if c.pitch in tubes else int(np.argmin([abs(note_to_midi(t) - note_to_midi(c.pitch)) for t in tubes]))
        options = [j for j in (i + 1, i - 1) if 0 <= j < len(tubes)]
        outside = [j for j in options if note_to_midi(tubes[j]) % 12 not in scale]
        out.append(ControlNote(c.onset_s, tubes[(outside or options)[0]], c.velocity))
    return out


def _flail(
    planned: list[ControlNote], available: tuple[str, ...], span_s: tuple[float, float], rng: np.random.Generator
) -> list[ControlNote]:
    n = len(planned)
    start, end = span_s
    for _ in range(1000):
        onsets = np.sort(rng.uniform(start, end, n))
        if n < 2 or np.min(np.diff(onsets)) >= FLAIL_MIN_IOI_S:
            break
    else:
        onsets = np.linspace(start, end, n)
    return [ControlNote(float(t), str(rng.choice(available)), 0.5) for t in onsets]


def control_notes(
    name: str,
    response: NotePlan,
    seed_notes: tuple[str, ...],
    seed_beats: tuple[float, ...],
    available: tuple[str, ...],
    rng: np.random.Generator,
) -> list[ControlNote]:
    """The robot part of control `name` for one planned session; `available` are the tubes the
    planner could use (never occluded, vibrating or unreachable ones)."""
    if name not in CONTROLS:
        raise ValueError(f"unknown validity control {name!r}; expected one of {CONTROLS}")
    planned = _planned(response)
    if name == "silence" or not planned:
        return []
    beat_s = 60.0 / response.tempo_bpm
    start = planned[0].onset_s
    if name == "planned_clean":
        return planned
    if name == "off_beat":
        signs = rng.choice((-1.0, 1.0), len(planned))
        return [ControlNote(c.onset_s + s * OFF_BEAT_S, c.pitch, c.velocity) for c, s in zip(planned, signs)]
    if name == "wrong_key":
        return _wrong_key(planned, available, seed_key(seed_notes)[2])
    if name == "flail":
        last = max(response.onset_s(n) + n.duration_beats * beat_s for n in response.notes)
        return _flail(planned, available, (start, last - 0.25 * beat_s), rng)
    if name == "monotone":
        tube = Counter(c.pitch for c in planned).most_common(1)[0][0]
        return [ControlNote(start + k * beat_s, tube, 0.5) for k in range(len(planned))]
    onsets = np.concatenate([[0.0], np.cumsum(seed_beats)[:-1]]) * beat_s + start  # echo
    return [ControlNote(float(t), n, 0.5) for t, n in zip(onsets, seed_notes) if n in available]


def clean_strikes(notes: list[ControlNote], rack_notes: tuple[str, ...]) -> list[ContactEvent]:
    """Clean strikes (mid-height) of `notes`; impulse proportional to velocity around a mezzo strike."""
    return [
        ContactEvent(
            "strike",
            "",
            rack_notes.index(c.pitch),
            -1,
            c.onset_s,
            c.onset_s + STRIKE_S,
            CLEAN_IMPULSE_NS * max(c.velocity, 0.1) / 0.5,
            (0.0, 0.0, 0.0),
            0.5,
            0.6,
            False,
        )
        for c in notes
        if c.pitch in rack_notes
    ]
