"""Spoken test utterances: text-to-speech from two Debian packages and a simulated room.

Used by the speech tests and `benchmarks/speech.py` to make instructions whose words are known.
A voice is `engine:name`: `espeak-ng:<voice>` (formant and Klatt synthesis, robotic) or
`flite:<voice>` (CMU Festival-lite; `slt` and `rms` are statistical-parametric voices trained on
recorded CMU ARCTIC speakers, closer to a human talker).
"""

from __future__ import annotations

import functools
import io
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

VOICES = ("espeak-ng:en-us+f2", "espeak-ng:en-us+klatt", "flite:slt", "flite:rms")
ENGINES = ("espeak-ng", "flite")


def split_voice(voice: str) -> tuple[str, str]:
    """(engine, voice name) of `engine:name`; ValueError names the expected form."""
    engine, sep, name = voice.partition(":")
    if not sep or engine not in ENGINES or not name:
        raise ValueError(f"voice {voice!r}: expected <engine>:<name> with engine one of {ENGINES}")
    return engine, name


def voice_available(voice: str) -> bool:
    """Whether the synthesiser program of `voice` is installed."""
    return shutil.which(split_voice(voice)[0]) is not None


@functools.cache
def flite_voices() -> tuple[str, ...]:
    """The voices `flite -lv` lists."""
    listing = subprocess.run(["flite", "-lv"], capture_output=True, text=True, check=True).stdout
    return tuple(listing.split(":", 1)[-1].split())


def speak(text: str, voice: str = VOICES[0], words_per_minute: int = 140) -> tuple[np.ndarray, int]:
    """(mono float32 samples, rate in Hz: 22050 for espeak-ng, 16000 for flite) of `text` spoken by
    `voice`. `words_per_minute` applies to espeak-ng; flite speaks at its voice's own rate."""
    import soundfile as sf

    engine, name = split_voice(voice)
    if shutil.which(engine) is None:
        raise RuntimeError(f"{engine} not found: apt-get install {engine}")
    if engine == "espeak-ng":
        result = subprocess.run([engine, "-v", name, "-s", str(words_per_minute), "--stdout", text], capture_output=True, check=False)
        wav = result.stdout
    else:
        if name not in flite_voices():  # flite falls back to its default voice without a word
            raise RuntimeError(f"flite has no voice {name!r}; it has {flite_voices()}")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "said.wav"
            result = subprocess.run([engine, "-voice", name, "-t", text, "-o", str(out)], capture_output=True, check=False)
            wav = out.read_bytes() if out.is_file() else b""
    if result.returncode != 0 or not wav:
        raise RuntimeError(f"{engine} voice {name} failed: {result.stderr.decode(errors='replace').strip() or 'no audio'}")
    audio, rate = sf.read(io.BytesIO(wav), dtype="float32")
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
