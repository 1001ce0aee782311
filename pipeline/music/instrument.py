"""A tuned percussion instrument as the recogniser knows it: note names, fundamentals, partials."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from pipeline.music.pitch import note_to_hz

CHIME_PARTIALS = (1.0, 2.757, 5.404, 8.933, 13.344)


@dataclass(frozen=True)
class Instrument:
    """`notes` ascending; `fundamentals_hz` the actual (possibly detuned) first partials;
    `partial_ratios` the overtone series relative to the fundamental."""

    notes: tuple[str, ...]
    fundamentals_hz: tuple[float, ...]
    partial_ratios: tuple[float, ...] = CHIME_PARTIALS

    def __post_init__(self) -> None:
        if len(self.notes) != len(self.fundamentals_hz) or len(self.notes) < 2:
            raise ValueError(
                f"instrument needs >= 2 notes with one fundamental each, got {len(self.notes)} notes, {len(self.fundamentals_hz)} fundamentals"
            )
        if not all(math.isfinite(f) and f > 0 for f in self.fundamentals_hz):
            raise ValueError(f"fundamentals_hz must be positive frequencies in Hz, got {self.fundamentals_hz}")
        if any(b <= a for a, b in zip(self.fundamentals_hz, self.fundamentals_hz[1:])):
            raise ValueError(f"fundamentals_hz must be strictly ascending, got {self.fundamentals_hz}")

    @classmethod
    def nominal(cls, notes: tuple[str, ...], partial_ratios: tuple[float, ...] = CHIME_PARTIALS) -> Instrument:
        """Equal-tempered fundamentals (A4 = 440 Hz)."""
        return cls(tuple(notes), tuple(note_to_hz(n) for n in notes), tuple(partial_ratios))

    @classmethod
    def from_json(cls, path: Path | str) -> Instrument:
        """{"notes": [...], "fundamentals_hz": [...] (optional: nominal), "partial_ratios": [...] (optional)}."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
            notes = tuple(data["notes"])
            freqs = tuple(float(f) for f in data.get("fundamentals_hz", [note_to_hz(n) for n in notes]))
            return cls(notes, freqs, tuple(data.get("partial_ratios", CHIME_PARTIALS)))
        except FileNotFoundError:
            raise FileNotFoundError(f"{path}: instrument file not found") from None
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(
                f"{path}: not an instrument description ({type(exc).__name__}: {exc}); expected keys notes, fundamentals_hz, partial_ratios"
            ) from exc

    def to_dict(self) -> dict:
        """The instrument as JSON values: notes, fundamentals (Hz), partial ratios."""
        return {"notes": list(self.notes), "fundamentals_hz": list(self.fundamentals_hz), "partial_ratios": list(self.partial_ratios)}

    def frequency(self, note: str) -> float:
        """The fundamental (Hz) of `note`, one of the instrument's notes."""
        return self.fundamentals_hz[self.notes.index(note)]
