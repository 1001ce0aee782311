"""The fixed prompt of the paper's planner (system line, anchors, motif, vision, task) and JSON
extraction from model output."""

from __future__ import annotations

import json
import re

from cocreation.planner.request import PlanRequest
from pipeline.music.structured_plan import DYNAMICS, HAND_ASSIGNMENTS, INTENTS, ROBOT_ROLES, StructuredPlan, validate_plan

SYSTEM_LINE = (
    "You are the musical planner of a two-arm robot that plays a chime rack with a human. Answer with one JSON object only, no prose."
)


def build_prompt(request: PlanRequest, anchors: list[dict] | None) -> str:
    """User prompt text. `anchors`: retrieved anchor rows (None for the unanchored baseline)."""
    parts = []
    if anchors:
        lines = [
            f"- style {a['style']}, {a['tempo_bpm']:.0f} bpm, {a['meter']}, {a['key']}; seed {' '.join(a['seed_notes'])}; expected plan {a['expected_plan']}"
            for a in anchors
        ]
        parts.append("Anchors (similar requests and the plans that fit them):\n" + "\n".join(lines))
    seed = " ".join(f"{n}:{d:g}" for n, d in zip(request.seed_notes, request.seed_durations_beats))
    parts.append(f"Motif (human seed, note:beats): {seed}")
    parts.append("Vision: the egocentric image shows the rack. " if request.frame_png else "Vision: no image. ")
    parts[-1] += (
        f"Available tubes: {', '.join(request.available_notes)}; occluded: {', '.join(request.occluded) or 'none'}; "
        f"still vibrating: {', '.join(request.vibrating) or 'none'}."
    )
    parts.append(
        f"Task: {request.instruction!r}. Reply with JSON keys intent ({'|'.join(INTENTS)}), style, tempo_bpm, meter, key, "
        f"human_seed (note names), robot_role ({'|'.join(ROBOT_ROLES)}), available_notes, max_latency_ms, "
        f"hand_assignment ({'|'.join(HAND_ASSIGNMENTS)}), dynamics ({'|'.join(DYNAMICS)})."
    )
    return "\n\n".join(parts)


class PlanParseError(ValueError):
    """Model output held no valid plan."""


def extract_plan(text: str) -> StructuredPlan:
    """The first JSON object in `text`, validated; PlanParseError says what was wrong."""
    match = re.search(r"\{.*\}", text, flags=re.DOTALL)
    if match is None:
        raise PlanParseError(f"no JSON object in model output: {text[:200]!r}")
    try:
        data = json.loads(match.group(0))
    except json.JSONDecodeError as exc:
        raise PlanParseError(f"model output is not valid JSON ({exc.msg} at {exc.pos}): {match.group(0)[:200]!r}") from None
    try:
        return validate_plan(data)
    except ValueError as exc:
        raise PlanParseError(str(exc)) from None
