"""How well spoken instructions survive recognition: word error rate, and whether the planner
reads the same intent and style from the transcript as from the words that were spoken."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from cocreation.planner.request import PlanRequest
from cocreation.speech.metrics import word_errors
from cocreation.speech.recognize import SpeechRecognizer
from cocreation.speech.synthesize import in_room, speak

PROBE_SEED = ("C4", "E4", "G4")  # the seed the planner is asked with; intent and style depend on the words only


@dataclass(frozen=True)
class SearchResult:
    """One recogniser search of an utterance: transcript, confidence, word errors against the spoken text,
    whether the intent survived."""

    transcript: str
    confidence: float
    errors: int  # word errors against the spoken text
    intent_recovered: bool  # the planner's intent from the transcript equals the one from the text
    style_recovered: bool


@dataclass(frozen=True)
class UtteranceResult:
    """Both searches' outcomes; `used(fallback_below)` applies the recogniser's choice."""

    text: str
    voice: str
    room: bool
    words: int
    vocabulary: SearchResult
    open: SearchResult

    def uses_open(self, fallback_below: float) -> bool:
        """The rule of `SpeechRecognizer.transcribe`."""
        return (not self.vocabulary.transcript or self.vocabulary.confidence < fallback_below) and bool(self.open.transcript)

    def used(self, fallback_below: float) -> SearchResult:
        """The search the pipeline uses: the open one when the vocabulary search's confidence is below
        `fallback_below`."""
        return self.open if self.uses_open(fallback_below) else self.vocabulary


def _recovered(r: SearchResult) -> bool:
    return r.intent_recovered and r.style_recovered


def _intent_style(parser, text: str, instrument: tuple[str, ...]) -> tuple[str, str]:
    plan = parser.parse(PlanRequest(text, PROBE_SEED, (1.0,) * len(PROBE_SEED), instrument)).plan
    return plan.intent, plan.style


def evaluate_utterances(
    texts: list[str],
    voices: tuple[str, ...],
    rooms: tuple[bool, ...],
    parser,
    recognizer: SpeechRecognizer,
    instrument: tuple[str, ...],
    seed: int = 0,
) -> list[UtteranceResult]:
    """Every text spoken by every voice, dry and/or in a room (noise seed: seed, text, voice)."""
    reference = {t: _intent_style(parser, t, instrument) for t in texts}
    planned: dict[str, tuple[str, str]] = {}

    def outcome(text: str, transcript: str, confidence: float) -> SearchResult:
        if transcript not in planned:
            planned[transcript] = _intent_style(parser, transcript, instrument) if transcript else ("", "")
        intent, style = planned[transcript]
        return SearchResult(
            transcript, confidence, word_errors(text, transcript)[0], intent == reference[text][0], style == reference[text][1]
        )

    results = []
    for v, voice in enumerate(voices):
        for i, text in enumerate(texts):
            audio, rate = speak(text, voice)
            for room in rooms:
                heard = in_room(audio, rate, seed=int(np.random.SeedSequence([seed, i, v]).generate_state(1)[0])) if room else audio
                t = recognizer.transcribe(heard, rate, f"utterance {i} ({voice})")
                results.append(
                    UtteranceResult(
                        text,
                        voice,
                        room,
                        word_errors(text, text)[1],
                        outcome(text, t.vocabulary_text, t.vocabulary_confidence),
                        outcome(text, t.open_text, t.open_confidence),
                    )
                )
    return results


def summarize(results: list[UtteranceResult], fallback_below: float) -> list[dict]:
    """One row per (voice, room): n, recovery rates of the used transcript (intent and style,
    each and both; also for each search alone) and word error rates."""
    rows = []
    for key in sorted({(r.voice, r.room) for r in results}):
        group = [r for r in results if (r.voice, r.room) == key]
        used = [r.used(fallback_below) for r in group]
        words = sum(r.words for r in group)
        rows.append(
            {
                "voice": key[0],
                "room": key[1],
                "n": len(group),
                "recovered": float(np.mean([_recovered(u) for u in used])),
                "intent_recovered": float(np.mean([u.intent_recovered for u in used])),
                "style_recovered": float(np.mean([u.style_recovered for u in used])),
                "recovered_vocabulary": float(np.mean([_recovered(r.vocabulary) for r in group])),
                "recovered_open": float(np.mean([_recovered(r.open) for r in group])),
                "wer": sum(u.errors for u in used) / words,
                "wer_vocabulary": sum(r.vocabulary.errors for r in group) / words,
                "wer_open": sum(r.open.errors for r in group) / words,
                "open_share": float(np.mean([r.uses_open(fallback_below) for r in group])),
            }
        )
    return rows


def as_dicts(results: list[UtteranceResult]) -> list[dict]:
    """The results as JSON values."""
    return [asdict(r) for r in results]
