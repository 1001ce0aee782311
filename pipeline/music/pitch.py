"""Pitch names, MIDI numbers and equal-tempered frequencies (A4 = 440 Hz)."""

from __future__ import annotations

import re

_NAME_RE = re.compile(r"^([A-Ga-g])([#b]?)(-?\d)$")
_STEP = {"C": 0, "D": 2, "E": 4, "F": 5, "G": 7, "A": 9, "B": 11}
_SHARP_NAMES = ["C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B"]


def note_to_midi(name: str) -> int:
    """'C4' -> 60, 'F#4' -> 66, 'Bb3' -> 58. Raises ValueError naming the bad input."""
    match = _NAME_RE.match(name.strip())
    if match is None:
        raise ValueError(f"note name {name!r}: expected a letter A-G, optional # or b, and an octave, e.g. 'C4' or 'F#4'")
    letter, accidental, octave = match.groups()
    offset = {"#": 1, "b": -1, "": 0}[accidental]
    return 12 * (int(octave) + 1) + _STEP[letter.upper()] + offset


def midi_to_note(midi: int) -> str:
    """60 -> 'C4' (sharps for accidentals)."""
    return f"{_SHARP_NAMES[midi % 12]}{midi // 12 - 1}"


def midi_to_hz(midi: float) -> float:
    """Equal temperament, A4 (MIDI 69) = 440 Hz."""
    return 440.0 * 2.0 ** ((midi - 69.0) / 12.0)


def note_to_hz(name: str) -> float:
    """Equal-tempered frequency (Hz, A4 = 440) of a scientific-pitch note name such as "C#5"."""
    return midi_to_hz(note_to_midi(name))
