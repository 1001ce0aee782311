"""Audio -> notes on a known instrument by what each strike adds (E-053): onsets moved to their
attack, the notes each onset newly sounds (`pipeline.music.strikes`: the ringing before it
subtracted, the new sound explained note by note), one note per strike, quantised to a beat grid.

It hears a re-strike of a still-ringing tube, a collision and a unison heard as its own onset
where `pipeline.music.transcribe` (an energy-gain test) misses about a third of them (E-049).
It is measured against clips whose every strike is known (`cocreation.hearing_bench`,
`tests/cocreation/test_hearing_targets.py`), the energy-gain recogniser reported beside it in
every study. The listeners' panel hears with it (E-060, once novelty was measured against chance),
and so does Acc_t in every striking trial (E-061).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np
from threadpoolctl import ThreadpoolController

from pipeline.music.instrument import Instrument
from pipeline.music.strikes import NewNote, StrikeAnalyser
from pipeline.music.transcribe import HOP, TranscribedNote, TranscriberConfig, detect_onsets, precise_fundamental, quantize

ATTACK_WINDOW_S = 0.0015  # energy window of the attack search (s)


@dataclass(frozen=True)
class StrikeHearingConfig:
    """Selected on the default sessions' known-strike clips (E-053)."""

    onset_delta: float = 0.05  # librosa peak-pick threshold on the normalised onset strength (low: the new-note test decides)
    min_gap_s: float = 0.03  # minimum time between two onsets (closer strikes are one onset: its window hears both)
    subdivisions: int = 4  # beat grid: 4 = sixteenth notes in x/4
    ringing_s: float = 0.12  # window before an onset whose ringing is subtracted (s)
    listen_s: float = 0.10  # window after an onset whose new sound is analysed (s)
    min_new_ratio: float = 0.1  # a note's new energy over the energy it was ringing with
    # (a tube that only keeps ringing: the continuation's error, ~0.005-0.08; a re-strike: 0.2-10)
    min_snr: float = 10.0  # a note's new energy over what the clip's quiet stretches hold in its partials
    min_share: float = 0.1  # a note explains at least this share of the onset's new sound (a strike's new sound is
    # mostly its partials, median 0.98; noise or hum leaking into a note's partials explains a few per cent)
    min_onset_weight: float = 0.5  # a note that was ringing: its new energy in the first half of the window over the
    # second half's; a strike starts at its onset (median 1.0), while the ringing's continuation, drifting off a
    # partial a little away from the instrument's ratio, grows late (0.07-0.43)
    step_min_ratio: float = 4.0  # a ringing note that fails the onset-weight test is struck where its new sound
    # steps up this much inside the window (E-061: a strike 20-40 ms after another is one onset to the
    # detector; a merged strike steps up 200-9,000x, a note leaking from another's strike 1-3x)
    step_min_weight: float = 0.6  # ... and decays after the step (a continuation drifting as t^2 weighs <= 0.51
    # after any step in the window's first half)
    step_shadow_s: float = 0.05  # a later onset this close after a step hears the stepped strike's continuation
    merge_s: float = 0.03  # detections of the same note closer than this are one strike (the most new energy wins)
    max_notes_per_onset: int = 1  # > 1: also report the runner-up notes struck at the same onset (two players)
    chord_ratio: float = 0.15  # a runner-up counts when its new energy is at least this share of the best note's


class _Candidate(NamedTuple):
    """A note an onset newly sounds, before detections of one strike are merged."""

    onset_s: float
    index: int  # the instrument's note index
    share: float
    energy: float
    stepped: bool  # found at the step in its new sound, not at the onset


def attack_time(y: np.ndarray, sr: int, onset_s: float) -> float:
    """The onset moved to its attack (s): where the energy of the signal's first difference (its
    upper partials and the mallet's click) rises fastest, within two frames before and one after
    `onset_s`. A frame-grid onset can sit 10-30 ms off the strike, and the windows before and
    after an onset must not straddle it."""
    width = max(1, int(ATTACK_WINDOW_S * sr))
    lo, hi = max(0, int(onset_s * sr) - 2 * HOP - width), min(len(y) - 1, int(onset_s * sr) + HOP + width)
    if hi - lo < 4 * width:
        return onset_s
    envelope = np.convolve(np.diff(y[lo : hi + 1].astype(np.float64)) ** 2, np.ones(width) / width, mode="valid") + 1e-20
    rise = np.log(envelope[width:]) - np.log(envelope[:-width])
    return (lo + int(np.argmax(rise)) + width) / sr


def strike_onsets(y: np.ndarray, sr: int, config: StrikeHearingConfig) -> list[float]:
    """Onset times (s), ascending, each at its attack."""
    frames = detect_onsets(y, sr, TranscriberConfig(onset_delta=config.onset_delta, min_gap_s=config.min_gap_s))
    return sorted({attack_time(y, sr, float(t)) for t in frames})


def struck_notes(
    y: np.ndarray, sr: int, onsets: list[float], instrument: Instrument, config: StrikeHearingConfig
) -> list[tuple[float, int, float]]:
    """(onset s, note index, share of the onset's new sound) of every strike, by time: the notes
    each onset newly sounds that pass the config's tests, a ringing note that fails the
    onset-weight test heard by the step in its new sound (`_stepped_strike`; a later onset's
    detection of that note within `step_shadow_s` is its continuation), one per strike
    (detections of one note within `merge_s` keep the one with the most new energy)."""
    analyser = StrikeAnalyser(y, sr, instrument, config.ringing_s, config.listen_s)
    candidates = []
    for i, t in enumerate(onsets):
        previous, following = onsets[i - 1] if i else None, onsets[i + 1] if i + 1 < len(onsets) else None
        notes = analyser.new_notes(t, previous, following, config.max_notes_per_onset, config.chord_ratio, config.min_onset_weight)
        for note in notes:
            if note.new_ratio < config.min_new_ratio or note.snr < config.min_snr or note.share < config.min_share:
                continue
            if not note.was_ringing or note.onset_weight >= config.min_onset_weight:
                candidates.append(_Candidate(t, note.index, note.share, note.energy, False))
            else:
                candidates += _stepped_strike(t, note, config)
    stepped = [c for c in candidates if c.stepped]
    candidates = [
        c
        for c in candidates
        if c.stepped or not any(s.index == c.index and 0 < c.onset_s - s.onset_s <= config.step_shadow_s for s in stepped)
    ]
    kept = []
    for c in candidates:
        rivals = [r for r in candidates if r.index == c.index and abs(r.onset_s - c.onset_s) < config.merge_s]
        if max(rivals, key=lambda r: r.energy).onset_s == c.onset_s:
            kept.append((c.onset_s, c.index, c.share))
    return sorted(kept)


def _stepped_strike(onset_s: float, note: NewNote, config: StrikeHearingConfig) -> list[_Candidate]:
    """The strike of a ringing note that failed the onset-weight test, at the step in its new
    sound (`strikes.Step`) where that sound steps up by `step_min_ratio` and decays after it: a
    strike the onset detector merged with an earlier one of another tube; none otherwise (the
    note's ringing drifting, or leaking from the onset's own strike)."""
    step = note.step
    if step is None or step.ratio < config.step_min_ratio or step.weight_after < config.step_min_weight:
        return []
    return [_Candidate(onset_s + step.at_s, note.index, note.share, note.energy, True)]


@cache
def _blas() -> ThreadpoolController:
    """The process's BLAS libraries (scanned once: a scan costs ~13 ms)."""
    return ThreadpoolController()


def hear_strikes(
    y: np.ndarray,
    sr: int,
    tempo_bpm: float,
    instrument: Instrument,
    config: StrikeHearingConfig = StrikeHearingConfig(),
    t0_s: float | None = None,
) -> list[TranscribedNote]:
    """Notes struck in mono audio `y` (float, any scale) at `sr` Hz on `instrument`, quantised at
    `tempo_bpm` (> 0); `confidence` is a note's share of its onset's new sound."""
    if not (math.isfinite(tempo_bpm) and tempo_bpm > 0):
        raise ValueError(f"tempo_bpm: expected a positive tempo in BPM, got {tempo_bpm}")
    y = np.asarray(y, dtype=np.float32)
    if y.ndim != 1:
        raise ValueError(f"expected mono audio, got shape {y.shape}")
    # Its least-squares systems are small (<= ~150 columns): on BLAS threads they wait on each other, and
    # on a machine whose cores are busy they wait on everything else (E-061: ~6x slower on 2 loaded cores).
    with _blas().limit(limits=1, user_api="blas"):
        found = [
            (t, precise_fundamental(y, sr, t, instrument.fundamentals_hz[k]), instrument.notes[k], share)
            for t, k, share in struck_notes(y, sr, strike_onsets(y, sr, config), instrument, config)
        ]
    beats, durations = quantize([f[0] for f in found], tempo_bpm, config.subdivisions, t0_s)
    return [TranscribedNote(t, b, d, f, n, c) for (t, f, n, c), b, d in zip(found, beats, durations)]
