"""The styles of the anchor bank and the documented rules that label a corpus tune with one.

A tune's style follows from its mode and its dance/song type (the ABC `R:` field of Ryan's
Mammoth Collection), with leaps and modal colour deciding 'mysterious'. These are heuristics
written down here, not listener judgements.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Style:
    """A musical style the anchors and planners share: its words, tempo range (bpm), dynamics, the robot's role
    and tempo marking."""

    name: str
    words: str  # descriptive words used in the retrieval text
    tempo_bpm: tuple[int, int]  # quarter-note BPM range
    dynamics: str
    robot_role: str
    tempo_marking: str


STYLES: dict[str, Style] = {
    s.name: s
    for s in (
        Style("joyful", "happy, bright, cheerful, celebratory, light", (112, 132), "mf", "accompaniment", "allegro"),
        Style("energetic", "fast, driving, lively, vigorous, busy", (132, 160), "f", "accompaniment", "presto"),
        Style("peaceful", "calm, gentle, serene, relaxed, flowing, tender, lullaby", (60, 80), "p", "harmony", "andante"),
        Style("dramatic", "intense, urgent, tense, powerful, stormy", (100, 128), "f", "counter_melody", "agitato"),
        Style("sad", "melancholy, sorrowful, mournful, grieving, lament", (56, 72), "p", "harmony", "adagio"),
        Style("playful", "bouncy, witty, jaunty, skipping, cheeky", (104, 124), "mf", "call_response", "allegretto"),
        Style("solemn", "stately, dignified, grave, ceremonial, march-like", (60, 84), "mp", "harmony", "maestoso"),
        Style("mysterious", "dark, eerie, strange, modal, hushed", (66, 90), "pp", "counter_melody", "misterioso"),
    )
}

FAST_TYPES = {
    "reel",
    "jig",
    "double jig",
    "single jig",
    "slip jig",
    "slide",
    "polka",
    "hornpipe",
    "clog",
    "breakdown",
    "quickstep",
    "galop",
    "fling",
}
BOUNCY_TYPES = {"hornpipe", "clog", "polka", "schottische", "strathspey", "fling", "highland"}
STATELY_TYPES = {"march", "set dance", "quadrille", "minuet", "hymn"}
SLOW_TYPES = {"air", "slow air", "lament", "song", "waltz", "mazurka", "barn dance"}


# Essen song types (German R: fields), matched as substrings.
SONG_SAD = ("klage", "trauer", "tod", "abschied")
SONG_SOLEMN = ("religi", "soldaten", "kriegs", "marsch", "choral")
SONG_DRAMATIC = ("ballade", "romanze")
SONG_JOYFUL = ("tanz", "scherz", "spott", "kinder")


def style_for(rhythm: str, mode: str, max_leap: int, has_tritone: bool) -> str:
    """Label a tune. `rhythm`: lower-case ABC R: field; `mode`: 'major', 'minor', 'dorian', 'mixolydian'…"""
    rhythm = rhythm.strip().lower()
    minor_like = mode in ("minor", "aeolian", "phrygian")
    if mode in ("dorian", "phrygian", "locrian") or (minor_like and (has_tritone or max_leap >= 7)):
        return "mysterious"
    if any(w in rhythm for w in SONG_SAD):
        return "sad"
    if any(w in rhythm for w in SONG_SOLEMN):
        return "solemn"
    if any(w in rhythm for w in SONG_DRAMATIC):
        return "dramatic" if minor_like else "peaceful"
    if any(w in rhythm for w in SONG_JOYFUL):
        return "joyful" if not minor_like else "playful"
    if "lied" in rhythm or "xiaodiao" in rhythm or "shange" in rhythm:  # other songs
        return "sad" if minor_like else "peaceful"
    if minor_like:
        if rhythm in FAST_TYPES or rhythm in BOUNCY_TYPES:
            return "dramatic"
        if rhythm in STATELY_TYPES:
            return "solemn"
        return "sad"
    if rhythm in STATELY_TYPES:
        return "solemn"
    if rhythm in SLOW_TYPES:
        return "peaceful"
    if rhythm in BOUNCY_TYPES:
        return "playful"
    if rhythm in ("reel", "breakdown", "quickstep", "galop"):
        return "energetic"
    return "joyful"


# Hand-made motifs (note, quarter-note duration) to fill styles the corpus labels rarely.
HANDMADE_MOTIFS: dict[str, tuple[tuple[tuple[str, float], ...], ...]] = {
    "joyful": (
        (("C4", 0.5), ("E4", 0.5), ("G4", 1.0), ("E4", 0.5), ("G4", 0.5), ("A4", 1.0)),
        (("G4", 0.5), ("A4", 0.5), ("G4", 0.5), ("E4", 0.5), ("C4", 1.0), ("D4", 1.0)),
    ),
    "energetic": ((("C4", 0.25), ("D4", 0.25), ("E4", 0.25), ("G4", 0.25), ("A4", 0.5), ("G4", 0.5), ("E4", 0.5), ("D4", 0.5)),),
    "peaceful": ((("E4", 1.0), ("G4", 1.0), ("A4", 2.0), ("G4", 2.0)), (("C4", 2.0), ("D4", 1.0), ("E4", 1.0), ("D4", 2.0))),
    "dramatic": (
        (("A4", 0.5), ("A4", 0.5), ("E4", 1.0), ("F4", 0.5), ("E4", 0.5), ("D4", 1.0)),
        (("E4", 1.0), ("A4", 1.0), ("G4", 0.5), ("F4", 0.5), ("E4", 1.0)),
    ),
    "sad": ((("A4", 1.5), ("G4", 0.5), ("F4", 1.0), ("E4", 2.0)), (("E4", 1.0), ("D4", 1.0), ("C4", 1.0), ("B4", 1.0), ("A4", 2.0))),
    "playful": ((("G4", 0.5), ("E4", 0.5), ("G4", 0.5), ("E4", 0.5), ("A4", 0.5), ("G4", 0.5), ("E4", 1.0)),),
    "solemn": ((("C4", 1.0), ("C4", 1.0), ("G4", 2.0), ("F4", 1.0), ("E4", 1.0), ("D4", 2.0)),),
    "mysterious": ((("B4", 1.5), ("F4", 1.5), ("E4", 1.0), ("A4", 2.0)), (("D4", 1.0), ("F4", 1.0), ("B4", 2.0), ("A4", 1.0))),
}
