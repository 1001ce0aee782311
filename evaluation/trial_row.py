"""One closed-loop trial as a typed row: what `evaluation.rollout.run_trial` returns, what
`copolicy evaluate` stores (`trials/<index>.json`, `trials.parquet`: one column a field) and what
the metrics, the seed statistics, the report and the co-creation performer read.

Times are in seconds, distances in metres, frequencies in Hz. The scenario part is
`evaluation.scenarios.Scenario.to_row()`; `seed` is the scenario's seed, `training_seed` that of
the checkpoint that acted (None for the scripted expert and its perturbations).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class TrialRow:
    """One trial: its scenario, the controller, what it struck and what was heard."""

    # the scenario
    suite: str
    group: str
    trial: int  # index in the scenario list
    seed: int  # the scenario's seed
    notes: list[str]  # the rack, lowest pitch first
    target_tube: int
    target_note: str
    hand: str  # the arm assigned to the note: "left" | "right"
    velocity: float  # in [0, 1]
    onset_s: float  # planned contact time
    tempo_bpm: float
    expert_mode: str  # the strike mode the scripted expert would choose
    n_tubes: int
    rack_spacing_m: float | None  # a drawn layout's spacing; None on the fixed rack
    trained_layout: bool  # the rack layout is of the trained family
    scene_json: str
    distractors_json: str
    occluded: list[int]
    vibrating: list[int]
    # the controller and its strike
    controller: str
    training_seed: int | None
    mode: str  # the controller's mode: "keyframe" | "chunk" | "refine"
    success: bool  # the target struck first and cleanly (`pipeline.sim.outcome`)
    reason: str  # why not, or "ok"
    first_tube: int  # -1: nothing struck
    arm_used: str  # "" without a strike
    impulse_ns: float  # of the first strike (N·s)
    strike_time_s: float  # -1: no strike
    timing_error_s: float  # strike time - planned onset; NaN without a strike
    heard_notes: list[str]  # the transcription of the trial's audio
    detected_hz: float  # NaN when nothing was heard after `listen_after_s`
    target_hz: float
    acc_a: float  # 1.0 | 0.0: the target struck (Acc_a)
    acc_t: float  # tuning accuracy of what was heard (Acc_t)
    acc_product: float  # acc_a x acc_t
    label: str  # error label (`evaluation.errors.LABELS`)
    min_rack_distance_m: float  # the mallet head's closest approach to the rack
    realised_mode: str  # the strike mode read from the arm's travel, or "no_contact"
    first_contact_s: float  # duration of the first strike's contact; NaN without one
    calls: int  # policy calls during the trial
    first_call_latency_s: float
    total_call_latency_s: float
    n_events: int  # contact events

    def to_dict(self) -> dict:
        """The row as plain JSON/Arrow values, one key a field."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping, source: str) -> TrialRow:
        """The row of a stored trial; `source` names the file in the error for a missing or an unknown field."""
        names = [f.name for f in dataclasses.fields(cls)]
        missing = [n for n in names if n not in values]
        unknown = sorted(set(values) - set(names))
        if missing or unknown:
            raise ValueError(
                f"{source}: not a trial row of this version (missing {missing or 'none'}, unknown {unknown or 'none'}); "
                "re-run `copolicy evaluate` into a fresh --out"
            )
        return cls(**{n: values[n] for n in names})


FIELDS = tuple(f.name for f in dataclasses.fields(TrialRow))
