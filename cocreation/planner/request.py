"""What a planner is asked: the instruction, the human seed and what the robot can play now."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pipeline.music.pitch import note_to_midi


@dataclass(frozen=True)
class PlanRequest:
    """`seed_notes` (pitch names) with `seed_durations_beats`; `instrument` ascending pitch names;
    `occluded` / `vibrating` / `unreachable` are tubes the robot must not play now (from c)."""

    instruction: str
    seed_notes: tuple[str, ...]
    seed_durations_beats: tuple[float, ...]
    instrument: tuple[str, ...]
    occluded: tuple[str, ...] = ()
    vibrating: tuple[str, ...] = ()
    unreachable: tuple[str, ...] = ()
    tempo_bpm: float | None = None  # explicit tempo overrides the planner's choice
    frame_png: bytes | None = None  # egocentric frame for vision-language backends

    def __post_init__(self) -> None:
        if not self.seed_notes:
            raise ValueError("seed_notes: expected at least one note")
        if len(self.seed_durations_beats) != len(self.seed_notes):
            raise ValueError(f"seed_durations_beats: expected {len(self.seed_notes)} values, got {len(self.seed_durations_beats)}")
        if not all(math.isfinite(d) and d > 0 for d in self.seed_durations_beats):
            raise ValueError(f"seed_durations_beats: expected positive durations in beats, got {list(self.seed_durations_beats)}")
        if self.tempo_bpm is not None and not (math.isfinite(self.tempo_bpm) and self.tempo_bpm > 0):
            raise ValueError(f"tempo_bpm: expected a positive tempo in BPM (or none: the planner chooses), got {self.tempo_bpm}")
        for n in (*self.seed_notes, *self.instrument, *self.occluded, *self.vibrating, *self.unreachable):
            note_to_midi(n)
        for field in ("occluded", "vibrating", "unreachable"):
            stray = [n for n in getattr(self, field) if n not in self.instrument]
            if stray:
                raise ValueError(f"{field}: {stray} are not notes of the instrument {list(self.instrument)}")
        if not self.available_notes:
            raise ValueError("no tube is available: every note is occluded, vibrating or unreachable")

    @property
    def available_notes(self) -> tuple[str, ...]:
        """The instrument's notes the robot may play: not occluded, not ringing, reachable."""
        blocked = set(self.occluded) | set(self.vibrating) | set(self.unreachable)
        return tuple(n for n in self.instrument if n not in blocked)
