"""Unit costs taken from a run's stage times give that run's stage times back through the cost model."""

from __future__ import annotations

import pytest

from benchmarks.cost_model import Work, estimate
from benchmarks.stage_costs import unit_costs

VARIANT = "bf16/foreach/1 thread, side by side"


def test_unit_costs_from_stage_times_reproduce_the_stage_times():
    work = [
        Work("collect@0", "collect_episode", 500),
        Work("train@gmp-0", "step:gmp", 1000),
        Work("train@gmp-1", "step:gmp", 1000),
        Work("evaluate@gmp", "trial:gmp", 870, 2),
        Work("report", "run:report", 1),
    ]
    seconds = {"collect@0": 175.0, "train@gmp-0": 400.0, "train@gmp-1": 420.0, "evaluate@gmp": 234.0, "report": 24.0}
    units = unit_costs(work, seconds, VARIANT)
    assert units["seconds_per_step"]["gmp"] == {VARIANT: pytest.approx(0.41)}  # the mean of the two seeds' runs
    assert units["trial_s"]["gmp"] == pytest.approx(234.0 * 2 / 870) and units["train_overhead"] == 0.0
    back = {item.stage: s for item, s in estimate(work, units, VARIANT)}
    assert back == pytest.approx({**seconds, "train@gmp-0": 410.0, "train@gmp-1": 410.0})


def test_a_stage_that_did_not_run_gives_no_unit_cost():
    units = unit_costs([Work("anchors", "run:anchors", 1)], {}, VARIANT)
    assert units["run_s"] == {} and estimate([Work("anchors", "run:anchors", 1)], units, VARIANT)[0][1] is None
