import numpy as np
import pytest

from evaluation.metrics import latency_summary, paired_acc_difference, striking_metrics


def _rows(acc_a, acc_t):
    return [
        {
            "acc_a": a,
            "acc_t": t,
            "label": "none" if a else "E_vis",
            "realised_mode": "front" if a else "no_contact",
            "timing_error_s": 0.01 if a else float("nan"),
        }
        for a, t in zip(acc_a, acc_t)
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


def test_paired_difference_pairs_by_seed_and_trial_and_ignores_unpaired_trials():
    full = [{**r, "trial": i % 4, "seed": i // 4} for i, r in enumerate(_rows([1] * 8, [1] * 8))]  # seeds 0, 1
    variant = [{**r, "trial": i, "seed": 0} for i, r in enumerate(_rows([1, 0, 1, 0], [1] * 4))]  # seed 0 only
    d = paired_acc_difference(full, variant, n_boot=500)
    assert d["n_pairs"] == 4 and d["mean"] == pytest.approx(0.5)
    assert d["ci95"][0] <= 0.5 <= d["ci95"][1] and d["ci95"][0] >= 0.0
    same = paired_acc_difference(variant, variant, n_boot=200)
    assert same["mean"] == 0.0 and same["ci95"] == [0.0, 0.0]
    with pytest.raises(ValueError, match="no paired trials"):
        paired_acc_difference(full, [{**variant[0], "seed": 7}])
