"""The cost model replays `copolicy.repro`'s order to give a profile's wall time."""

from __future__ import annotations

import pytest

from benchmarks.cost_model import repro_wall_seconds
from copolicy.repro import PlannedStage


def test_wall_time_runs_one_core_stages_side_by_side_and_waits_for_upstream():
    stages = [
        PlannedStage("data", frozenset(), 2),
        PlannedStage("train@a", frozenset({"data"}), 1),
        PlannedStage("train@b", frozenset({"data"}), 1),
        PlannedStage("train@c", frozenset({"data"}), 1),
        PlannedStage("evaluate", frozenset({"train@a", "train@b", "train@c"}), 2),
    ]
    seconds = {"data": 10.0, "train@a": 100.0, "train@b": 60.0, "train@c": 30.0, "evaluate": 20.0}
    assert repro_wall_seconds(stages, seconds, 2) == 10 + 100 + 20  # c starts when b ends, beside a
    assert repro_wall_seconds(stages, seconds, 1) == sum(seconds.values())
    with pytest.raises(ValueError, match="never start: evaluate"):
        repro_wall_seconds([stages[-1]], seconds, 2)
