"""Was a strike good? The action-success criteria (Acc_a) from contact events."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from pipeline.sim.config import ContactConfig
from pipeline.sim.contacts import ContactEvent

FAILURE_REASONS = (
    "no_contact",
    "wrong_tube_first",
    "muted",
    "too_weak",
    "too_hard",
    "double_strike",
    "other_tube_touched",
    "frame_contact",
    "occluder_contact",
)


@dataclass(frozen=True)
class StrikeOutcome:
    """success: target tube struck first, impulse inside the audible band, no other tube, frame or
    occluder touched by a mallet, no muting contact, no second strike. `reason` is "ok" or the first
    failed criterion (in FAILURE_REASONS order)."""

    success: bool
    reason: str
    first_tube: int  # -1 if no mallet touched a tube
    arm: str
    impulse_ns: float
    strike_time_s: float

    def to_dict(self) -> dict:
        """The outcome as JSON values."""
        return asdict(self)


def assess_strike(events: list[ContactEvent], target_tube: int, config: ContactConfig) -> StrikeOutcome:
    """Judge a single-note strike from all contact events of the episode."""
    mallet_tube = [e for e in events if e.kind in ("strike", "mute")]
    if not mallet_tube:
        return StrikeOutcome(False, "no_contact", -1, "", 0.0, -1.0)
    first = min(mallet_tube, key=lambda e: e.t_start_s)

    def result(reason: str) -> StrikeOutcome:
        return StrikeOutcome(reason == "ok", reason, first.tube, first.arm, first.impulse_ns, first.t_start_s)

    low, high = config.audible_impulse_ns
    on_target = [e for e in mallet_tube if e.tube == target_tube]
    checks = (
        ("wrong_tube_first", first.tube != target_tube),
        ("muted", any(e.kind == "mute" or e.muted for e in on_target)),
        ("too_weak", first.impulse_ns < low),
        ("too_hard", first.impulse_ns > high),
        ("double_strike", sum(e.kind == "strike" for e in on_target) > 1),
        ("other_tube_touched", any(e.tube != target_tube for e in mallet_tube)),
        ("frame_contact", any(e.kind == "frame" for e in events)),
        ("occluder_contact", any(e.kind == "occluder" for e in events)),
    )
    for reason, failed in checks:
        if failed:
            return result(reason)
    return result("ok")
