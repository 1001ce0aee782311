"""The words a co-creation instruction is made of, and the unigram language model that
constrains the recogniser to them.

The vocabulary is the project's own: the style names and their descriptive words
(`cocreation.anchors.styles.STYLES`), the tempo words the planners parse (`TEMPO_WORDS`, the
styles' tempo markings), the robot roles, the intent words `intent_from_instruction` reads,
dynamics, note names, and a fixed list of English function words that carry them.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from cocreation.anchors.bank import TEMPO_WORDS
from cocreation.anchors.styles import STYLES
from infra.atomic import atomic_open
from pipeline.music.structured_plan import ROBOT_ROLES

INTENT_WORDS = (
    "echo",
    "repeat",
    "copy",
    "same",
    "back",
    "accompany",
    "support",
    "along",
    "continue",
    "finish",
    "complete",
    "create",
    "answer",
    "reply",
    "respond",
    "response",
    "improvise",
)
MUSIC_WORDS = (
    "play",
    "melody",
    "tune",
    "phrase",
    "line",
    "motif",
    "notes",
    "note",
    "rhythm",
    "beat",
    "tempo",
    "sound",
    "music",
    "song",
    "chime",
    "chimes",
    "loud",
    "quiet",
    "soft",
    "softly",
    "loudly",
    "gently",
    "slowly",
    "quickly",
    "strong",
    "bold",
    "big",
    "hard",
    "high",
    "low",
    "sharp",
    "flat",
    "waltz",
    "march",
    "hymn",
    "dance",
)
NOTE_WORDS = ("c", "d", "e", "f", "g", "a", "b", "three", "four", "five", "six")
FUNCTION_WORDS = (
    "a",
    "an",
    "the",
    "and",
    "or",
    "but",
    "me",
    "my",
    "i",
    "you",
    "your",
    "it",
    "its",
    "this",
    "that",
    "with",
    "to",
    "of",
    "in",
    "on",
    "for",
    "like",
    "up",
    "down",
    "under",
    "over",
    "something",
    "some",
    "little",
    "make",
    "give",
    "keep",
    "let's",
    "please",
    "now",
    "just",
    "very",
    "more",
    "less",
    "not",
    "nothing",
    "is",
    "be",
    "can",
    "could",
    "would",
    "go",
    "get",
    "have",
    "do",
    "let",
    "us",
    "we",
    "together",
    "company",
    "bit",
)


def project_vocabulary() -> tuple[str, ...]:
    """Sorted, lower-case words of the instruction vocabulary (before the dictionary check)."""
    words: set[str] = set()
    for style in STYLES.values():
        words.add(style.name)
        words.update(re.findall(r"[a-z']+", style.words.lower()))
        words.add(style.tempo_marking)
    words.update(TEMPO_WORDS)
    for role in ROBOT_ROLES:
        words.update(role.split("_"))
    words.update(INTENT_WORDS + MUSIC_WORDS + NOTE_WORDS + FUNCTION_WORDS)
    return tuple(sorted(words))


def write_unigram_arpa(words: tuple[str, ...], path: Path | str) -> Path:
    """An ARPA unigram model giving every word (and the sentence end) the same probability;
    written atomically. The recogniser then chooses among these words only."""
    if not words:
        raise ValueError("write_unigram_arpa: expected at least one word")
    log_p = math.log10(1.0 / (len(words) + 1))
    lines = ["\\data\\", f"ngram 1={len(words) + 2}", "", "\\1-grams:", "-99.0000 <s> 0.0000", f"{log_p:.4f} </s> 0.0000"]
    lines += [f"{log_p:.4f} {w} 0.0000" for w in words]
    lines += ["", "\\end\\", ""]
    path = Path(path)
    with atomic_open(path, "w") as handle:
        handle.write("\n".join(lines))
    return path
