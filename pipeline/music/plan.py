"""Note plans: what the robot is asked to play (N^r)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from pipeline.music.pitch import note_to_midi

HANDS = ("left", "right")


@dataclass(frozen=True)
class Note:
    """One note. Onset and duration in beats; `velocity` is the dynamic in [0, 1] (0.5 = mezzo);
    `hand` is "left", "right" or None (the operator chooses)."""

    pitch: str
    onset_beats: float
    duration_beats: float = 1.0
    velocity: float = 0.5
    hand: str | None = None

    def __post_init__(self) -> None:
        note_to_midi(self.pitch)  # validates the name
        if self.onset_beats < 0 or self.duration_beats <= 0:
            raise ValueError(f"note {self.pitch}: onset_beats must be >= 0 and duration_beats > 0")
        if not 0.0 <= self.velocity <= 1.0:
            raise ValueError(f"note {self.pitch}: velocity must be in [0, 1], got {self.velocity}")
        if self.hand not in (None, *HANDS):
            raise ValueError(f"note {self.pitch}: hand must be one of {HANDS} or null, got {self.hand!r}")


@dataclass(frozen=True)
class NotePlan:
    """Notes at `tempo_bpm`; beat 0 sounds `lead_in_s` seconds after the plan starts."""

    notes: tuple[Note, ...]
    tempo_bpm: float = 120.0
    meter: str = "4/4"
    lead_in_s: float = 0.8

    def __post_init__(self) -> None:
        if not 20.0 <= self.tempo_bpm <= 300.0:
            raise ValueError(f"tempo_bpm must be in [20, 300], got {self.tempo_bpm}")

    def onset_s(self, note: Note) -> float:
        """Seconds from the plan's start to `note`'s onset (lead-in + beats at the plan's tempo)."""
        return self.lead_in_s + note.onset_beats * 60.0 / self.tempo_bpm

    def to_dict(self) -> dict:
        """The plan as JSON values."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> NotePlan:
        """The plan `to_dict` wrote."""
        values = dict(data)
        values["notes"] = tuple(Note(**n) for n in values["notes"])
        return cls(**values)
