"""Transcription benchmark on synthesized chime audio (the same modal synthesis as the simulator):
onset F1 (50 ms tolerance), note accuracy, cents error of F_s, and seconds per audio second, for
single strikes and 8-note sequences at 120 BPM with ringing overlap, at SNR 20 / 10 / 0 dB.

Run: `.venv/bin/python benchmarks/transcription.py [--trials 30]`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipeline.music.instrument import Instrument
from pipeline.music.transcribe import transcribe
from pipeline.sim.audio import synthesize
from pipeline.sim.config import DIATONIC7, SoundConfig
from pipeline.sim.contacts import ContactEvent

RATE = 22050
TOLERANCE_S = 0.05


def session(rng: np.random.Generator, n_notes: int, instrument: Instrument, detune_cents: np.ndarray):
    """Reference (onset_s, tube) list and the clean audio."""
    tubes = rng.integers(0, len(instrument.notes), n_notes)
    onsets = 0.3 + 0.5 * np.arange(n_notes) + rng.uniform(-0.01, 0.01, n_notes)  # 120 BPM
    events = [
        ContactEvent(
            "strike",
            "left",
            int(k),
            -1,
            float(t),
            float(t) + 0.004,
            float(rng.uniform(0.008, 0.03)),
            (0.0, 0.0, 0.0),
            float(rng.uniform(0.3, 0.72)),
            0.6,
            False,
        )
        for k, t in zip(tubes, onsets)
    ]
    freqs = np.array(instrument.fundamentals_hz) * 2 ** (detune_cents / 1200)
    audio = synthesize(events, freqs, (), float(onsets[-1]) + 0.5, SoundConfig(noise_rms=0.0, hum_rms=0.0), RATE, rng)
    return list(zip(onsets.tolist(), tubes.tolist())), audio, freqs


def add_noise(audio: np.ndarray, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    signal_rms = np.sqrt(np.mean(audio**2))
    return audio + rng.standard_normal(len(audio)).astype(np.float32) * signal_rms / 10 ** (snr_db / 20)


def match(reference: list[tuple[float, int]], detected: list) -> list[tuple[int, object]]:
    """Greedy one-to-one onset matching within the tolerance: (reference index, detected note)."""
    used, pairs = set(), []
    for i, (t, _) in enumerate(reference):
        best = min(
            (j for j in range(len(detected)) if j not in used and abs(detected[j].onset_s - t) <= TOLERANCE_S),
            key=lambda j: abs(detected[j].onset_s - t),
            default=None,
        )
        if best is not None:
            used.add(best)
            pairs.append((i, detected[best]))
    return pairs


def run(trials: int, n_notes: int, snr_db: float, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    instrument = Instrument.nominal(DIATONIC7)
    tp = fp = fn = correct = total = 0
    cents, compute, audio_s = [], 0.0, 0.0
    for _ in range(trials):
        detune = rng.uniform(-6, 6, len(DIATONIC7))
        reference, audio, freqs = session(rng, n_notes, instrument, detune)
        noisy = add_noise(audio, snr_db, rng)
        known = Instrument(instrument.notes, tuple(freqs.tolist()))  # the rack's measured tuning
        start = time.perf_counter()
        detected = transcribe(noisy, RATE, 120.0, known)
        compute += time.perf_counter() - start
        audio_s += len(noisy) / RATE
        pairs = match(reference, detected)
        tp += len(pairs)
        fp += len(detected) - len(pairs)
        fn += len(reference) - len(pairs)
        total += len(reference)
        for i, note in pairs:
            tube = reference[i][1]
            if note.note == instrument.notes[tube]:
                correct += 1
                cents.append(abs(1200 * np.log2(note.frequency_hz / freqs[tube])))
    f1 = 2 * tp / (2 * tp + fp + fn) if tp else 0.0
    return {
        "onset_f1": f1,
        "note_accuracy": correct / total,
        "cents_mean": float(np.mean(cents)) if cents else float("nan"),
        "cents_p95": float(np.percentile(cents, 95)) if cents else float("nan"),
        "s_per_audio_s": compute / audio_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    transcribe(np.zeros(RATE, np.float32), RATE, 120.0, Instrument.nominal(DIATONIC7))  # JIT warm-up, not timed
    for label, n_notes in (("single strikes", 1), ("8-note sequences, 120 BPM", 8)):
        for snr in (20.0, 10.0, 0.0):
            r = run(args.trials, n_notes, snr, args.seed)
            print(
                f"{label:27s} SNR {snr:4.0f} dB: onset F1 {r['onset_f1']:.3f}, note accuracy {r['note_accuracy']:.3f}, "
                f"|cents| mean {r['cents_mean']:.2f} p95 {r['cents_p95']:.2f}, {r['s_per_audio_s']:.4f} s per audio s ({args.trials} trials, seed {args.seed})"
            )


if __name__ == "__main__":
    main()
