"""Offline speech recognition of an instruction (pocketsphinx, its bundled en-US model).

Two searches over the same audio: `vocabulary` (a unigram model over
`vocabulary.project_vocabulary()`: the words the planners act on) and `open` (pocketsphinx's
general trigram model). The vocabulary transcript is used unless its sentence posterior falls
below `fallback_below`, a sign that the speaker used words outside the vocabulary; then the
open transcript is. Both transcripts and the choice go into the record.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cocreation.speech.vocabulary import project_vocabulary, write_unigram_arpa

SAMPLE_RATE_HZ = 16000  # the acoustic model's rate
MIN_RMS = 1e-3  # below this (full scale 1.0) the file is taken as silent
MIN_SECONDS = 0.3


class SpeechError(ValueError):
    """Audio that cannot be transcribed (unreadable, silent, too short, nothing recognised)."""


@dataclass(frozen=True)
class Transcript:
    """What the recogniser heard: the text the planner gets, its confidence, the search used and both searches'
    texts."""

    text: str  # the transcript the planner is given
    confidence: float  # sentence posterior probability of `text` under its search, in [0, 1]
    search: str  # "vocabulary" or "open"
    vocabulary_text: str
    vocabulary_confidence: float
    open_text: str
    open_confidence: float
    duration_s: float
    decode_ms: float

    def to_dict(self) -> dict:
        """The transcript as JSON values."""
        return asdict(self)


def load_speech(path: Path | str) -> tuple[np.ndarray, int]:
    """(mono float32 samples, sample rate) of an audio file; SpeechError names the file if it is
    unreadable, empty, shorter than MIN_SECONDS or silent."""
    import soundfile as sf

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: instruction audio not found")
    try:
        audio, rate = sf.read(path, dtype="float32", always_2d=True)
    except (sf.LibsndfileError, RuntimeError) as exc:
        raise SpeechError(f"{path}: not a readable audio file ({exc})") from None
    audio = audio.mean(axis=1)
    check_speech(audio, rate, str(path))
    return audio, int(rate)


def check_speech(audio: np.ndarray, rate: int, where: str) -> None:
    """Raise SpeechError naming `where` for audio too short or too quiet to hold an instruction."""
    if len(audio) < MIN_SECONDS * rate:
        raise SpeechError(f"{where}: {len(audio) / rate:.2f} s of audio; an instruction needs at least {MIN_SECONDS} s")
    rms = float(np.sqrt(np.mean(np.square(audio, dtype=np.float64))))
    if not np.isfinite(rms) or rms < MIN_RMS:
        raise SpeechError(f"{where}: the audio is silent (RMS {rms:.1e} < {MIN_RMS:.0e} of full scale)")


def to_pcm16(audio: np.ndarray, rate: int) -> bytes:
    """16 kHz 16-bit PCM bytes (polyphase resampling, which low-passes before decimating)."""
    from math import gcd

    from scipy.signal import resample_poly

    audio = np.asarray(audio, dtype=np.float64)
    if rate != SAMPLE_RATE_HZ:
        g = gcd(SAMPLE_RATE_HZ, rate)
        audio = resample_poly(audio, SAMPLE_RATE_HZ // g, rate // g)
    return (np.clip(audio, -1.0, 1.0) * 32767.0).astype("<i2").tobytes()


class SpeechRecognizer:
    """`transcribe(audio, rate) -> Transcript`. Decoders are built once (about 1 s)."""

    def __init__(
        self, fallback_below: float = 1e-5
    ):  # selected on the check and check2 session sets (benchmarks/speech.py --fallback-sweep)
        from pocketsphinx import Decoder, get_model_path

        self.fallback_below = fallback_below
        dictionary = Path(get_model_path()) / "en-us" / "cmudict-en-us.dict"
        known = {line.split(maxsplit=1)[0] for line in dictionary.read_text().splitlines() if line}
        self.vocabulary = tuple(w for w in project_vocabulary() if w in known)
        with tempfile.TemporaryDirectory() as tmp:
            arpa = write_unigram_arpa(self.vocabulary, Path(tmp) / "vocabulary.arpa")
            self._vocabulary = Decoder(samprate=SAMPLE_RATE_HZ, lm=str(arpa), loglevel="FATAL")
        self._open = Decoder(samprate=SAMPLE_RATE_HZ, loglevel="FATAL")

    @staticmethod
    def _decode(decoder, pcm: bytes) -> tuple[str, float]:
        decoder.start_utt()
        decoder.process_raw(pcm, full_utt=True)
        decoder.end_utt()
        hyp = decoder.hyp()
        return (hyp.hypstr.strip(), float(min(max(hyp.prob, 0.0), 1.0))) if hyp is not None else ("", 0.0)

    def transcribe(self, audio: np.ndarray, rate: int, where: str = "audio") -> Transcript:
        """The transcript of mono `audio` at `rate` Hz: the vocabulary search, or the open one when that is not
        confident."""
        check_speech(np.asarray(audio), rate, where)
        start = time.perf_counter()
        pcm = to_pcm16(audio, rate)
        vocab_text, vocab_conf = self._decode(self._vocabulary, pcm)
        open_text, open_conf = self._decode(self._open, pcm)
        use_open = (not vocab_text or vocab_conf < self.fallback_below) and bool(open_text)
        text, conf, search = (open_text, open_conf, "open") if use_open else (vocab_text, vocab_conf, "vocabulary")
        if not text:
            raise SpeechError(f"{where}: no words recognised")
        return Transcript(
            text, conf, search, vocab_text, vocab_conf, open_text, open_conf, len(audio) / rate, (time.perf_counter() - start) * 1e3
        )


def transcribe_file(path: Path | str, recognizer: SpeechRecognizer | None = None) -> Transcript:
    """The transcript of the speech file at `path`."""
    audio, rate = load_speech(path)
    return (recognizer or SpeechRecognizer()).transcribe(audio, rate, str(path))
