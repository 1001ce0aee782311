import numpy as np
import pytest

from evaluation.metrics import latency_summary, striking_metrics
from tests.helpers import trial_row


def _rows(acc_a, acc_t):
    return [
        trial_row(
            trial=i,
            acc_a=float(a),
            acc_t=float(t),
            success=bool(a),
            reason="ok" if a else "no_contact",
            label="none" if a else "E_vis",
            realised_mode="front" if a else "no_contact",
            timing_error_s=0.01 if a else float("nan"),
        )
        for i, (a, t) in enumerate(zip(acc_a, acc_t))
    ]


def test_acc_is_the_product_of_means_and_the_trial_mean_is_reported_beside_it():
    rows = _rows([1, 1, 0, 0], [1.0, 0.5, 1.0, 0.0])
    m = striking_metrics(rows, n_boot=500)
    assert m["acc_a"]["mean"] == 0.5 and m["acc_t"]["mean"] == 0.625
    assert m["acc"]["mean"] == pytest.approx(0.3125) and m["acc_trial_mean"]["mean"] == pytest.approx(0.375)
    assert m["labels"] == {"none": 2, "E_sem": 0, "E_vis": 2, "E_exec": 0} and m["n"] == 4
    assert m["acc_a_by_realised_mode"] == {"front": 1.0, "no_contact": 0.0}
    low, high = m["acc_a"]["ci95"]
    assert 0.0 <= low <= 0.5 <= high <= 1.0


def test_confidence_intervals_shrink_with_more_trials_and_are_seeded():
    rng = np.random.default_rng(0)
    small = _rows(rng.random(20) < 0.7, np.ones(20))
    large = _rows(rng.random(400) < 0.7, np.ones(400))

    def width(m):
        return m["acc_a"]["ci95"][1] - m["acc_a"]["ci95"][0]

    assert width(striking_metrics(large, 500)) < width(striking_metrics(small, 500))
    assert striking_metrics(small, 500) == striking_metrics(small, 500)
    with pytest.raises(ValueError, match="no trials"):
        striking_metrics([])


def test_freq_is_one_over_the_median_latency():
    s = latency_summary([0.01, 0.02, 0.03, 1.0], threads=1)
    assert s["median_ms"] == pytest.approx(25.0) and s["freq_hz"] == pytest.approx(40.0) and s["calls"] == 4
