"""The seed-and-scene bootstrap on synthetic methods whose true accuracy and variances are known."""

import dataclasses

import numpy as np
import pytest

from evaluation.metrics import striking_metrics
from evaluation.seed_stats import (
    Z_95,
    Z_POWER_80,
    method_summary,
    paired_difference,
    probability_of_improvement,
    resolving_design,
    seed_scene,
    verdict,
)
from evaluation.trial_row import TrialRow
from tests.helpers import trial_row


def _rows(acc_a: np.ndarray, acc_t: np.ndarray | None = None, seeds=None) -> list[TrialRow]:
    """Trial rows of a (k, m) matrix: row i is training seed `seeds[i]`, column j trial j."""
    acc_t = np.ones_like(acc_a, dtype=float) if acc_t is None else acc_t
    seeds = list(range(acc_a.shape[0])) if seeds is None else seeds
    return [
        trial_row(training_seed=seeds[i], trial=j, acc_a=float(acc_a[i, j]), acc_t=float(acc_t[i, j]), timing_error_s=0.0)
        for i in range(acc_a.shape[0])
        for j in range(acc_a.shape[1])
    ]


def _method(rng: np.random.Generator, seeds: int, scenes: int, mean: float, seed_sd: float) -> np.ndarray:
    """Bernoulli strikes whose success rate varies between training runs (sd `seed_sd`)."""
    p = np.clip(rng.normal(mean, seed_sd, seeds), 0.0, 1.0)
    return (rng.random((seeds, scenes)) < p[:, None]).astype(float)


def test_the_matrix_names_a_seed_that_missed_a_scene():
    rows = _rows(np.ones((2, 3)))
    with pytest.raises(ValueError, match="training seed 1 has no trial 2"):
        seed_scene(rows[:-1])
    data = seed_scene(rows)
    assert data.seeds == (0, 1) and data.scenes == (0, 1, 2) and data.acc.shape == (2, 3)


def test_per_seed_values_are_each_runs_own_means_and_acc_is_the_product_of_means():
    acc_a = np.array([[1, 1, 0, 0], [1, 1, 1, 1]], dtype=float)
    acc_t = np.array([[1, 0.5, 1, 1], [1, 1, 1, 0.5]])
    s = method_summary(seed_scene(_rows(acc_a, acc_t)), n_boot=300)
    assert s["n_seeds"] == 2 and s["n_scenes"] == 4 and s["n"] == 8 and s["seed_variance"]
    assert s["acc_a"]["mean"] == pytest.approx(0.75) and s["acc"]["mean"] == pytest.approx(0.75 * acc_t.mean())
    assert [p["acc_a"] for p in s["per_seed"]] == [0.5, 1.0]
    assert s["per_seed"][0]["acc"] == pytest.approx(0.5 * 0.875)


def test_seed_variance_widens_the_interval_that_trial_resampling_makes_too_narrow():
    # Three runs that strike 0.6, 0.9 and 1.0 on 200 scenes each: the trials are plentiful, the runs few.
    rng = np.random.default_rng(1)
    acc_a = np.stack([rng.random(200) < p for p in (0.6, 0.9, 1.0)]).astype(float)
    rows = _rows(acc_a)
    trial_only = striking_metrics(rows, 1000)["acc_a"]["ci95"]
    both = method_summary(seed_scene(rows), 1000)["acc_a"]["ci95"]
    assert (both[1] - both[0]) > 2.5 * (trial_only[1] - trial_only[0])


def test_the_two_level_interval_covers_the_methods_true_accuracy():
    # A method's true accuracy is 0.8; each training run's success rate is drawn around it (sd 0.1).
    # Over 100 replications of "train 5 seeds, evaluate 60 scenes each", the two-level 95 % CI holds
    # 0.8 far more often than the trial-only CI does, and close to its nominal rate (the percentile
    # bootstrap with 5 runs is a little narrow: it cannot see more spread than 5 runs show).
    rng = np.random.default_rng(2)
    hits_both = hits_trials = 0
    reps = 100
    for r in range(reps):
        rows = _rows(_method(rng, 5, 60, 0.8, 0.1))
        low, high = method_summary(seed_scene(rows), 200, seed=r)["acc_a"]["ci95"]
        hits_both += low <= 0.8 <= high
        low, high = striking_metrics(rows, 200, seed=r)["acc_a"]["ci95"]
        hits_trials += low <= 0.8 <= high
    assert hits_both / reps >= 0.8
    assert hits_trials / reps <= 0.7
    assert hits_both > hits_trials + 0.15 * reps


def test_one_seed_gives_a_scene_only_interval_and_says_so():
    s = method_summary(seed_scene(_rows(np.array([[1.0, 0.0, 1.0, 1.0]]), seeds=[None])), 300)
    assert not s["seed_variance"] and s["n_seeds"] == 1 and s["per_seed"][0]["seed"] is None
    low, high = s["acc_a"]["ci95"]
    assert low < 0.75 < high


def test_the_difference_pairs_scenes_and_resamples_each_methods_seeds_on_its_own():
    # a: seed rows constant (all of the variance between seeds); b: every scene alike on every seed.
    a = seed_scene(_rows(np.array([[1.0] * 50, [0.0] * 50])))
    b = seed_scene(_rows(np.full((3, 50), 0.5), seeds=[10, 11, 12]))
    d = paired_difference(a, b, n_boot=600)
    assert d["mean"] == pytest.approx(0.0) and d["n_scenes"] == 50 and d["seeds_a"] == [0, 1] and d["seeds_b"] == [10, 11, 12]
    assert d["var_scenes"] == pytest.approx(0.0) and d["var_seeds"] > 0.05
    assert d["ci95"][0] <= -0.4 and d["ci95"][1] >= 0.4  # drawing seed 0 twice, or seed 1 twice, is half the resamples
    assert verdict(d["ci95"]) == "unresolved at this n"


def test_the_difference_uses_only_the_scenes_both_ran():
    a = seed_scene(_rows(np.ones((1, 6))))
    b = seed_scene([r for r in _rows(np.zeros((1, 10))) if r.trial >= 4])
    d = paired_difference(a, b, n_boot=200)
    assert d["n_scenes"] == 2 and d["mean"] == 1.0 and d["ci95"] == [1.0, 1.0] and verdict(d["ci95"]) == "reproduces"
    with pytest.raises(ValueError, match="share no scene"):
        paired_difference(a, seed_scene([dataclasses.replace(r, trial=r.trial + 100) for r in _rows(np.ones((1, 3)))]))


def test_probability_of_improvement_is_one_for_dominance_and_a_half_for_equals():
    ones, zeros = seed_scene(_rows(np.ones((3, 20)))), seed_scene(_rows(np.zeros((2, 20))))
    assert probability_of_improvement(ones, zeros) == 1.0 and probability_of_improvement(zeros, ones) == 0.0
    assert probability_of_improvement(ones, ones) == 0.5
    # one seed of a strikes everything, the other nothing; b strikes half the scenes: P = 1/2
    a = seed_scene(_rows(np.array([[1.0] * 20, [0.0] * 20])))
    b = seed_scene(_rows(np.array([[1.0, 0.0] * 10])))
    assert probability_of_improvement(a, b) == pytest.approx(0.5)
    d = paired_difference(ones, zeros, n_boot=200)
    assert d["p_improvement"] == {"mean": 1.0, "ci95": [1.0, 1.0]}


def test_resolving_design_inverts_the_variance_model():
    # Var(k, m) = 0.02 / k + 0.01 / m (measured 0.01 at k = 2 and 0.0001 at m = 100); delta 0.1 needs
    # Var <= (0.1 / 2.80)^2 = 0.001276: at m = 100 that is k >= 0.02 / (0.001276 - 0.0001) = 17.0.
    r = resolving_design(0.1, var_seeds=0.01, var_scenes=0.0001, seeds=2, scenes=100)
    target = (0.1 / (Z_95 + Z_POWER_80)) ** 2
    assert r["seeds_at_scenes"] == int(np.ceil(0.02 / (target - 0.0001)))
    assert r["seeds_at_scenes"] == 18 and not r["resolved_now"] and r["seed_term_known"]
    assert r["scenes_at_seeds"] is None  # at 2 seeds the seed term alone (0.01) is above the target
    assert r["seeds_at_5x_scenes"] == int(np.ceil(0.02 / (target - 0.0001 / 5)))
    big = resolving_design(0.5, 0.0001, 0.0001, 3, 100)
    assert big["resolved_now"] and big["seeds_at_scenes"] == 1
    scenes = resolving_design(0.1, 0.0001, 0.01, 5, 100)  # seeds nearly exact: scenes are what is missing
    assert scenes["scenes_at_seeds"] == int(np.ceil(1.0 / (target - 0.0001)))
    assert resolving_design(0.0, 0.01, 0.01, 3, 100)["seeds_at_scenes"] is None
    assert not resolving_design(0.1, 0.0, 0.0001, 1, 100)["seed_term_known"]


def test_verdicts_follow_the_ci_and_the_claimed_direction():
    assert verdict([0.01, 0.2]) == "reproduces" and verdict([-0.2, -0.01]) == "does not reproduce"
    assert verdict([-0.1, 0.1]) == "unresolved at this n" and verdict([-0.2, -0.01], direction=-1) == "reproduces"


def test_summaries_are_deterministic_for_a_seed():
    rows = _rows(_method(np.random.default_rng(3), 3, 40, 0.7, 0.1))
    assert method_summary(seed_scene(rows), 200, seed=4) == method_summary(seed_scene(rows), 200, seed=4)
