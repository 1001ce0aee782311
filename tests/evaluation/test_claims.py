"""The claims table on synthetic runs whose verdicts are known."""

import numpy as np

from evaluation.reporting.claims import claims_table, speed_claim
from evaluation.reporting.collect import EvalRun, RunData
from tests.helpers import trial_row


def _runs(row: str, suite: str, rates: list[float], scenes: int, rng: np.random.Generator, latency_ms: float = 10.0) -> list[EvalRun]:
    """One evaluation run per training seed; seed s strikes each scene with probability rates[s]."""
    runs = []
    for seed, rate in enumerate(rates):
        hits = rng.random(scenes) < rate
        trials = [
            trial_row(
                controller=row,
                suite=suite,
                training_seed=seed,
                trial=j,
                acc_a=float(h),
                acc_t=1.0 if h else 0.0,
                label="none" if h else "E_vis",
                timing_error_s=0.0,
            )
            for j, h in enumerate(hits)
        ]
        samples = list(latency_ms * (1 + 0.05 * rng.standard_normal(20)))
        runs.append(EvalRun(row, suite, seed, trials, {"latency": {"samples_ms": samples}}))
    return runs


def test_each_claim_gets_the_verdict_its_evidence_supports():
    rng = np.random.default_rng(0)
    evals = (
        _runs("gmp", "default", [0.9, 0.92, 0.88], 120, rng, 10.0)
        + _runs("diffusion", "default", [0.45, 0.5, 0.55], 120, rng, 500.0)
        + _runs("bc_resnet", "default", [0.9, 0.85, 0.93], 120, rng)
        + _runs("gmp", "ablation", [0.8, 0.82, 0.78], 90, rng)
        + _runs("gmp_no_gsa", "ablation", [1.0], 90, rng)
        + _runs("gmp_no_densenet", "ablation", [0.3], 90, rng)
    )
    claims = {c.claim: c for c in claims_table(RunData(evals=evals), n_boot=400)}
    dp = claims["GMP Acc > Diffusion Policy Acc"]
    assert dp.verdict == "reproduces" and dp.ci95[0] > 0.2 and dp.n == "120 scenes × seeds {0, 1, 2} vs {0, 1, 2}"
    assert float(dp.p_improvement.split()[0]) > 0.6
    bc = claims["GMP Acc > BC (RH20T-style) Acc"]
    assert bc.verdict == "unresolved at this n" and bc.resolves_at.startswith("ΔAcc ") and " seeds " in bc.resolves_at
    assert claims["Removing the GSA lowers Acc"].verdict == "does not reproduce"  # the variant strikes more
    densenet = claims["Removing the DenseNet block lowers Acc"]
    assert densenet.verdict == "reproduces" and "one training seed" not in densenet.note  # GMP has three seeds
    assert claims["GMP Acc > ACT Acc"].verdict == "not run in this profile"
    assert claims["GMP Freq ≥ 18× Diffusion Policy's (DDPM-100)"].verdict == "reproduces"


def test_the_speed_claim_is_unresolved_when_the_ratio_straddles_eighteen():
    rng = np.random.default_rng(1)
    evals = _runs("gmp", "default", [0.9], 10, rng, 10.0) + _runs("diffusion", "default", [0.5], 10, rng, 180.0)
    evals[0].metrics["latency"]["samples_ms"] = list(np.linspace(7, 13, 21))
    claim = speed_claim(RunData(evals=evals), n_boot=400)
    assert claim.verdict == "unresolved at this n" and claim.ci95[0] < 18 < claim.ci95[1]
    evals[1].metrics["latency"]["samples_ms"] = [50.0] * 20
    assert speed_claim(RunData(evals=evals), n_boot=400).verdict == "does not reproduce"
