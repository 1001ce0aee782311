"""The structured plan Z_t a planner must produce (paper: Parse_VLM output), validated on every path."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from pipeline.music.pitch import note_to_midi

INTENTS = ("create", "accompany", "echo", "continue")
ROBOT_ROLES = ("accompaniment", "counter_melody", "harmony", "call_response", "echo")
DYNAMICS = ("pp", "p", "mp", "mf", "f", "ff")
HAND_ASSIGNMENTS = ("alternate", "left", "right", "by_register")


class PlanValidationError(ValueError):
    """A structured plan field is missing, of the wrong type or out of range."""


@dataclass(frozen=True)
class StructuredPlan:
    """Z_t. Notes are pitch names (e.g. 'E4'); tempo in quarter-note BPM; latency in ms."""

    intent: str
    style: str
    tempo_bpm: float
    meter: str
    key: str
    human_seed: tuple[str, ...]
    robot_role: str
    available_notes: tuple[str, ...]
    max_latency_ms: float
    hand_assignment: str
    dynamics: str

    def to_dict(self) -> dict[str, Any]:
        """The plan as JSON values (tuples as lists)."""
        data = asdict(self)
        data["human_seed"] = list(self.human_seed)
        data["available_notes"] = list(self.available_notes)
        return data


def _check(condition: bool, field: str, expected: str, value: Any) -> None:
    if not condition:
        raise PlanValidationError(f"plan.{field}: expected {expected}, got {value!r}")


def validate_plan(data: Any) -> StructuredPlan:
    """Build a StructuredPlan from untrusted data (e.g. model JSON), naming the first bad field."""
    _check(isinstance(data, dict), "<root>", "a JSON object", type(data).__name__)
    names = [f.name for f in fields(StructuredPlan)]
    missing = [n for n in names if n not in data]
    _check(not missing, ",".join(missing) or "-", "all fields present", "missing")
    extra = sorted(set(data) - set(names))
    _check(not extra, ",".join(extra) or "-", f"only the fields {names}", "unknown field(s)")
    _check(data["intent"] in INTENTS, "intent", f"one of {INTENTS}", data["intent"])
    _check(isinstance(data["style"], str) and data["style"].strip() != "", "style", "a non-empty string", data["style"])
    tempo = data["tempo_bpm"]
    _check(
        isinstance(tempo, (int, float)) and not isinstance(tempo, bool) and 30 <= tempo <= 240, "tempo_bpm", "a number in [30, 240]", tempo
    )
    meter = data["meter"]
    _check(
        isinstance(meter, str) and meter.count("/") == 1 and all(p.isdigit() for p in meter.split("/")),
        "meter",
        "a time signature like '4/4'",
        meter,
    )
    _check(isinstance(data["key"], str) and data["key"] != "", "key", "a key name like 'C major'", data["key"])
    for field in ("human_seed", "available_notes"):
        notes = data[field]
        _check(isinstance(notes, (list, tuple)) and all(isinstance(n, str) for n in notes), field, "a list of note names", notes)
        for n in notes:
            try:
                note_to_midi(n)
            except ValueError:
                _check(False, field, "note names like 'E4'", n)
    _check(len(data["available_notes"]) > 0, "available_notes", "at least one note", data["available_notes"])
    _check(data["robot_role"] in ROBOT_ROLES, "robot_role", f"one of {ROBOT_ROLES}", data["robot_role"])
    latency = data["max_latency_ms"]
    _check(
        isinstance(latency, (int, float)) and not isinstance(latency, bool) and latency > 0, "max_latency_ms", "a positive number", latency
    )
    _check(data["hand_assignment"] in HAND_ASSIGNMENTS, "hand_assignment", f"one of {HAND_ASSIGNMENTS}", data["hand_assignment"])
    _check(data["dynamics"] in DYNAMICS, "dynamics", f"one of {DYNAMICS}", data["dynamics"])
    return StructuredPlan(
        data["intent"],
        data["style"],
        float(tempo),
        meter,
        data["key"],
        tuple(data["human_seed"]),
        data["robot_role"],
        tuple(data["available_notes"]),
        float(latency),
        data["hand_assignment"],
        data["dynamics"],
    )
