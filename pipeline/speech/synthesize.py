"""Spoken test utterances: espeak-ng text-to-speech (a Debian package) and a simulated room.

Used by the speech tests and `benchmarks/speech.py` to make instructions whose words are known.
"""

from __future__ import annotations

import io
import shutil
import subprocess

import numpy as np

VOICES = ("en-us+f2", "en-us+klatt")  # two espeak-ng voices: a female formant voice and the Klatt synthesiser


def espeak_available() -> bool:
    return shutil.which("espeak-ng") is not None


def speak(text: str, voice: str = VOICES[0], words_per_minute: int = 140) -> tuple[np.ndarray, int]:
    """(mono float32 samples, 22050 Hz) of `text` spoken by espeak-ng `voice`."""
    import soundfile as sf

    if not espeak_available():
        raise RuntimeError("espeak-ng not found: apt-get install espeak-ng")
    result = subprocess.run(["espeak-ng", "-v", voice, "-s", str(words_per_minute), "--stdout", text], capture_output=True, check=False)
    if result.returncode != 0 or not result.stdout:
        raise RuntimeError(f"espeak-ng -v {voice} failed: {result.stderr.decode(errors='replace').strip()}")
    audio, rate = sf.read(io.BytesIO(result.stdout), dtype="float32")
    return audio, int(rate)


def in_room(audio: np.ndarray, rate: int, seed: int, snr_db: float = 15.0, rt60_s: float = 0.3, drr_db: float = 6.0) -> np.ndarray:
    """`audio` as heard in a room: convolved with an exponentially decaying noise impulse
    response (reverberation time `rt60_s`; direct path at unit gain, the reverberant tail `drr_db`
    below it, as a talker about a metre from the microphone) plus pink background
    noise at `snr_db` below the speech power. Deterministic in `seed`; same length as `audio`."""
    rng = np.random.default_rng(seed)
    n_ir = int(rt60_s * rate)
    t = np.arange(n_ir) / rate
    ir = rng.standard_normal(n_ir) * np.exp(-6.9 * t / rt60_s)
    ir[0] = 0.0
    ir *= np.sqrt(10 ** (-drr_db / 10) / np.sum(ir**2))  # reverberant energy drr_db below the direct path's
    ir[0] = 1.0
    wet = np.convolve(audio, ir)[: len(audio)]
    spectrum = np.fft.rfft(rng.standard_normal(len(audio)))
    spectrum /= np.sqrt(np.maximum(np.fft.rfftfreq(len(audio), 1.0 / rate), 20.0))  # 1/f power: pink
    noise = np.fft.irfft(spectrum, len(audio))
    speech_power = np.mean(wet**2)
    noise *= np.sqrt(speech_power / 10 ** (snr_db / 10) / np.mean(noise**2))
    mixed = wet + noise
    return (mixed / max(1.0, np.abs(mixed).max())).astype(np.float32)
