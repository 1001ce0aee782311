"""Audio -> notes: onset detection (librosa spectral flux), pitch by template matching against
the known instrument's partials (or yin for an unknown instrument), quantisation to a beat grid.

Template matching: for each onset, the magnitude spectrum just after it minus the spectrum just
before it (so a tube still ringing from an earlier strike does not count again) is scored
against every note's partial series; the best note's fundamental is then located precisely
(zero-padded FFT, parabolic interpolation) to give the detected frequency F_s.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from pipeline.music.instrument import Instrument
from pipeline.music.pitch import midi_to_note

HOP = 256
PRE_S = 0.12  # spectrum window before the onset
POST_S = 0.2  # spectrum window after the onset (template matching)
PITCH_S = 0.35  # window for the precise fundamental
SEARCH_CENTS = 40.0


@dataclass(frozen=True)
class TranscriberConfig:
    """Onset picking and pitch assignment settings of the transcriber (thresholds, minimum gap in s, beat grid)."""

    onset_delta: float = 0.1  # librosa peak-pick threshold on the normalised onset strength
    min_gap_s: float = 0.06  # minimum time between two onsets
    subdivisions: int = 4  # beat grid: 4 = sixteenth notes in x/4
    min_confidence: float = 0.3  # drop onsets whose template margin is below this (noise transients)
    min_gain: float = 2.2  # energy after/before the onset in the chosen note's partial bands (known instrument);
    # a tube that only keeps ringing measures 1.4-2.0 under noise, a fresh strike tens to hundreds,
    # a re-strike of a still-ringing tube about 2-4 depending on phase
    merge_s: float = 0.15  # detections of the same note closer than this are one strike (highest gain wins)
    min_snr: float = 3.0  # known instrument: the note's partial amplitude after the onset over the clip's quietest
    # window (the room's noise and hum); rejects onsets that noise and servo hum alone produce
    max_notes_per_onset: int = 1  # > 1: also report the runner-up notes struck at the same onset (two players)
    chord_ratio: float = 0.35  # a runner-up counts when its template score is at least this share of the best


@dataclass(frozen=True)
class TranscribedNote:
    """One heard note: onset (s and beats), duration (beats), frequency F_s (Hz), nearest instrument note and
    confidence."""

    onset_s: float
    onset_beats: float
    duration_beats: float
    frequency_hz: float  # F_s
    note: str
    confidence: float  # template margin (known instrument) or voicing share (yin), 0..1

    def to_dict(self) -> dict:
        """The note as JSON values."""
        return asdict(self)


def _spectrum(y: np.ndarray, start: int, stop: int, n_fft: int) -> np.ndarray:
    seg = y[max(0, start) : max(0, min(len(y), stop))]
    if len(seg) < 16:
        return np.zeros(n_fft // 2 + 1)
    return np.abs(np.fft.rfft(seg * np.hanning(len(seg)), n_fft))


def _band_max(spec: np.ndarray, freqs: np.ndarray, f: float, cents: float) -> float:
    lo, hi = f * 2 ** (-cents / 1200), f * 2 ** (cents / 1200)
    band = (freqs >= lo) & (freqs <= hi)
    return float(spec[band].max()) if band.any() else 0.0


def precise_fundamental(y: np.ndarray, sr: int, onset_s: float, f_guess: float) -> float:
    """F_s (Hz): the peak within `SEARCH_CENTS` of `f_guess` in the `PITCH_S` window from 10 ms
    after the onset (zero-padded FFT, parabolic interpolation); `f_guess` when none is found."""
    start = int(onset_s * sr) + int(0.01 * sr)
    n = int(PITCH_S * sr)
    n_fft = 1 << 16
    spec = _spectrum(y, start, start + n, n_fft)
    freqs = np.fft.rfftfreq(n_fft, 1.0 / sr)
    lo, hi = f_guess * 2 ** (-SEARCH_CENTS / 1200), f_guess * 2 ** (SEARCH_CENTS / 1200)
    idx = np.flatnonzero((freqs >= lo) & (freqs <= hi))
    if len(idx) < 3:
        return f_guess
    k = idx[np.argmax(spec[idx])]
    a, b, c = np.log(spec[k - 1 : k + 2] + 1e-12)
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    return float((k + shift) * sr / n_fft)


def detect_onsets(y: np.ndarray, sr: int, config: TranscriberConfig) -> np.ndarray:
    """Onset times (s)."""
    import librosa

    envelope = librosa.onset.onset_strength(y=y, sr=sr, hop_length=HOP, pad_mode="reflect")  # zero padding fakes an onset at t = 0
    frames = librosa.onset.onset_detect(
        onset_envelope=envelope,
        sr=sr,
        hop_length=HOP,
        delta=config.onset_delta,
        wait=max(1, int(config.min_gap_s * sr / HOP)),
        units="frames",
    )
    return librosa.frames_to_time(frames, sr=sr, hop_length=HOP)


def quietest_spectrum(y: np.ndarray, sr: int) -> np.ndarray:
    """Magnitude spectrum of the clip's lowest-RMS window of the template length: the noise floor."""
    n, hop = int((POST_S - 0.01) * sr), int(0.05 * sr)
    starts = range(0, max(1, len(y) - n + 1), hop)
    start = min(starts, key=lambda k: float(np.mean(y[k : k + n] ** 2)))
    return _spectrum(y, start, start + n, 1 << 13)


def match_template(
    y: np.ndarray,
    sr: int,
    onset_s: float,
    instrument: Instrument,
    floor: np.ndarray | None = None,
    notes: int = 1,
    chord_ratio: float = 1.0,
) -> list[tuple[int, float, float, float]]:
    """[(note index, confidence, gain, snr)] of the strike at `onset_s`, best first: the best note
    and up to `notes - 1` runners-up whose template score is at least `chord_ratio` of the best.
    Confidence is a note's template score margin over the best note not reported; gain is its
    partial energy after the onset over before it (about 1 for a tube that only keeps ringing);
    snr is its partial amplitude after the onset over the `floor` spectrum's (inf without a floor)."""
    n_fft = 1 << 13
    t = int(onset_s * sr)
    post = _spectrum(y, t + int(0.01 * sr), t + int(POST_S * sr), n_fft)
    pre = _spectrum(y, t - int(PRE_S * sr), t - int(0.03 * sr), n_fft)
    pre *= np.sqrt((POST_S - 0.01) / (PRE_S - 0.03))  # equal-length energy scaling
    novelty = np.maximum(post - pre, 0.0)
    freqs = np.fft.rfftfreq(n_fft, 1.0 / sr)
    weights = 1.0 / np.arange(1, len(instrument.partial_ratios) + 1)

    def template(spec: np.ndarray, f0: float) -> float:
        return sum(w * _band_max(spec, freqs, f0 * r, SEARCH_CENTS) for w, r in zip(weights, instrument.partial_ratios) if f0 * r < sr / 2)

    scores = np.array([template(novelty, f0) for f0 in instrument.fundamentals_hz])
    order = np.argsort(-scores)
    chosen = [int(order[0])] + [int(k) for k in order[1:notes] if scores[k] >= chord_ratio * scores[order[0]]]
    rest = scores[order[len(chosen)]] if len(order) > len(chosen) else 0.0
    out = []
    for k in chosen:
        f0 = instrument.fundamentals_hz[k]
        gain = (template(post, f0) / (template(pre, f0) + 1e-12)) ** 2
        snr = template(post, f0) / (template(floor, f0) + 1e-12) if floor is not None else float("inf")
        out.append((k, float((scores[k] - rest) / scores[k]) if scores[k] > 0 else 0.0, float(gain), float(snr)))
    return out


def yin_pitch(y: np.ndarray, sr: int, onset_s: float) -> tuple[float, float]:
    """(frequency Hz, voiced share) over the post-onset window, for unknown instruments."""
    import librosa

    t = int(onset_s * sr)
    seg = y[t + int(0.02 * sr) : t + int(PITCH_S * sr)]
    if len(seg) < 2048:
        return float("nan"), 0.0
    f0 = librosa.yin(seg, fmin=80.0, fmax=2000.0, sr=sr, frame_length=2048)
    f0 = f0[np.isfinite(f0)]
    return (float(np.median(f0)), 1.0) if len(f0) else (float("nan"), 0.0)


def quantize(onsets_s: list[float], tempo_bpm: float, subdivisions: int, t0_s: float | None = None) -> tuple[list[float], list[float]]:
    """Onsets and durations in beats on a 1/`subdivisions` grid; beat 0 = `t0_s` (default: first onset)."""
    if not onsets_s:
        return [], []
    beat = 60.0 / tempo_bpm
    t0 = onsets_s[0] if t0_s is None else t0_s
    beats = [round((t - t0) / beat * subdivisions) / subdivisions for t in onsets_s]
    durations = [max(1.0 / subdivisions, b - a) for a, b in zip(beats, beats[1:])] + [1.0]
    return beats, durations


def transcribe(
    y: np.ndarray,
    sr: int,
    tempo_bpm: float,
    instrument: Instrument | None,
    config: TranscriberConfig = TranscriberConfig(),
    t0_s: float | None = None,
) -> list[TranscribedNote]:
    """Notes heard in mono audio `y` (float, any scale) at `sr` Hz, quantised at `tempo_bpm` (> 0)."""
    if not (math.isfinite(tempo_bpm) and tempo_bpm > 0):
        raise ValueError(f"tempo_bpm: expected a positive tempo in BPM, got {tempo_bpm}")
    y = np.asarray(y, dtype=np.float32)
    if y.ndim != 1:
        raise ValueError(f"expected mono audio, got shape {y.shape}")
    onsets = [float(t) for t in detect_onsets(y, sr, config)]
    found = []
    candidates = []
    floor = quietest_spectrum(y, sr) if instrument is not None and onsets else None
    for t in onsets:
        if instrument is not None:
            for index, confidence, gain, snr in match_template(y, sr, t, instrument, floor, config.max_notes_per_onset, config.chord_ratio):
                if confidence >= config.min_confidence and gain >= config.min_gain and snr >= config.min_snr:
                    candidates.append((t, index, confidence, gain))
        else:
            f_s, voiced = yin_pitch(y, sr, t)
            if math.isfinite(f_s):
                found.append((t, f_s, midi_to_note(int(round(69 + 12 * math.log2(f_s / 440.0)))), voiced))
    for t, index, confidence, _ in candidates:
        rivals = [c for c in candidates if c[1] == index and abs(c[0] - t) < config.merge_s]
        if max(rivals, key=lambda c: c[3])[0] != t:
            continue  # another detection of the same strike is stronger
        f_s = precise_fundamental(y, sr, t, instrument.fundamentals_hz[index])
        found.append((t, f_s, instrument.notes[index], confidence))
    beats, durations = quantize([f[0] for f in found], tempo_bpm, config.subdivisions, t0_s)
    return [TranscribedNote(t, b, d, f, n, c) for (t, f, n, c), b, d in zip(found, beats, durations)]


def load_audio(path: Path | str) -> tuple[np.ndarray, int]:
    """Mono float32 audio and its sample rate; a clear error for unreadable files."""
    import soundfile as sf

    try:
        data, sr = sf.read(str(path), dtype="float32", always_2d=True)
    except Exception as exc:
        raise ValueError(f"{path}: not a readable audio file ({exc})") from None
    bad = int(np.count_nonzero(~np.isfinite(data)))
    if bad:
        raise ValueError(f"{path}: {bad} of {data.size} samples are NaN or infinite; expected finite audio")
    return data.mean(axis=1), int(sr)
