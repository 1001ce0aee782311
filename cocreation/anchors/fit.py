"""Fit a phrase onto an instrument and tag its playability."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.music.pitch import midi_to_note, note_to_midi


def transpose_onto(midi: tuple[int, ...], instrument: tuple[str, ...]) -> tuple[int, ...] | None:
    """The transposition of `midi` whose every note is on the instrument, nearest the original
    pitch level; None when no transposition fits (range too wide or notes off the scale)."""
    available = {note_to_midi(n) for n in instrument}
    lo, hi = min(available), max(available)
    best = None
    for shift in range(lo - min(midi), hi - max(midi) + 1):
        if all(m + shift in available for m in midi) and (best is None or abs(shift) < abs(best)):
            best = shift
    return None if best is None else tuple(m + best for m in midi)


@dataclass(frozen=True)
class Playability:
    """Whether a phrase fits the instrument: in range, largest leap and span (semitones), notes per second
    against the arms' limit."""

    in_range: bool
    max_leap_semitones: int
    span_semitones: int
    notes_per_s: float
    max_notes_per_s: float  # what the two arms sustain, alternating
    playable: bool

    def tags(self) -> list[str]:
        """The phrase's playability as retrieval tags (in range, leap, span, tempo, "playable")."""
        out = ["in_range" if self.in_range else "out_of_range", f"max_leap_{self.max_leap_semitones}", f"span_{self.span_semitones}"]
        out.append("tempo_ok" if self.notes_per_s <= self.max_notes_per_s else "too_dense")
        return out + (["playable"] if self.playable else [])


def playability(
    notes: tuple[str, ...], durations_ql: tuple[float, ...], tempo_bpm: float, instrument: tuple[str, ...], tempo_limit_bpm: float
) -> Playability:
    """Range against the rack, largest leap, and note density vs what two alternating arms sustain."""
    midi = [note_to_midi(n) for n in notes]
    in_range = all(n in instrument for n in notes)
    leaps = np.abs(np.diff(midi)) if len(midi) > 1 else np.zeros(1)
    seconds = sum(durations_ql) * 60.0 / tempo_bpm
    rate = len(notes) / seconds if seconds > 0 else float("inf")
    limit = 2.0 * tempo_limit_bpm / 60.0
    return Playability(in_range, int(leaps.max()), int(max(midi) - min(midi)), float(rate), float(limit), bool(in_range and rate <= limit))


def names(midi: tuple[int, ...]) -> tuple[str, ...]:
    """Scientific-pitch names of MIDI notes."""
    return tuple(midi_to_note(m) for m in midi)
