"""The paper's claims, one row each: this pipeline's measurement, its uncertainty and a verdict.

A striking claim is a difference of Acc (product of means) between two rows on one suite, paired
on scenes with each row's training seeds resampled (`evaluation.seed_stats`); its verdict is
"reproduces" when the 95 % CI lies on the claimed side of zero, "does not reproduce" when it lies
on the other side, else "unresolved at this n" with the seeds and scenes that would resolve a gap
of the measured size. The speed claim compares post-command latencies measured in the same
runtime (eager PyTorch, one thread, batch one) for both policies. Co-creation claims come from the
study's summary (`cocreation.claims`) and carry their rating source.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evaluation.reporting.collect import RunData
from evaluation.reporting.tables import LABEL_OF, difference
from evaluation.seed_stats import verdict

PAPER_FREQ_RATIO = 18.6 / 1.01  # the paper's Table (chime striking): GMP 18.6 Hz, Diffusion Policy 1.01 Hz


@dataclass(frozen=True)
class Claim:
    """One row of the claims table: the claim, the paper's value, this pipeline's value with its 95% CI, n,
    P(improvement), the verdict and what would resolve it."""

    claim: str
    paper: str  # what the paper reports
    measured: str  # this pipeline's value, formatted
    ci95: tuple[float, float] | None
    n: str  # scenes x seeds, or ratings
    p_improvement: str
    verdict: str
    resolves_at: str = ""  # for an unresolved claim: what n would resolve a gap of the measured size
    note: str = ""


def _seeds(seeds: list) -> str:
    named = [s for s in seeds if s is not None]
    return "{" + ", ".join(str(s) for s in named) + "}" if named else "–"


def _resolution(d: dict) -> str:
    r = d["resolves_at"]
    if d["mean"] == 0:
        return "no difference measured"
    parts = []
    if not r["seed_term_known"]:
        parts.append("seed variance unknown (one training seed a side)")
    if r["seeds_at_scenes"] is not None:
        parts.append(f"{r['seeds_at_scenes']} seeds a method at {r['scenes']} scenes")
    if r["scenes_at_seeds"] is not None:
        parts.append(f"{r['scenes_at_seeds']} scenes at {r['seeds']} seeds")
    if r["seeds_at_5x_scenes"] is not None and r["seeds_at_scenes"] is None:
        parts.append(f"{r['seeds_at_5x_scenes']} seeds at {5 * r['scenes']} scenes")
    if len(parts) == (0 if r["seed_term_known"] else 1):
        parts.append("more than 100 seeds: a gap this small is not worth resolving")
    return f"ΔAcc {d['mean']:+.3f} needs " + "; ".join(parts) + " (95 % CI excluding 0, 80 % power)"


def difference_claim(data: RunData, claim: str, paper: str, a: str, b: str, suite: str, n_boot: int) -> Claim:
    """Claim "Acc(a) > Acc(b) on `suite`"; "not run" when either row is missing."""
    d = difference(data, a, b, suite, n_boot)
    if d is None:
        return Claim(
            claim,
            paper,
            "not run",
            None,
            "–",
            "–",
            "not run in this profile",
            note=f"needs evaluations of {LABEL_OF.get(a, a)} and {LABEL_OF.get(b, b)} on suite {suite}",
        )
    result = verdict(d["ci95"])
    poi = d["p_improvement"]
    return Claim(
        claim,
        paper,
        f"ΔAcc {d['mean']:+.3f}",
        tuple(d["ci95"]),
        f"{d['n_scenes']} scenes × seeds {_seeds(d['seeds_a'])} vs {_seeds(d['seeds_b'])}",
        f"{poi['mean']:.2f} [{poi['ci95'][0]:.2f}, {poi['ci95'][1]:.2f}]",
        result,
        _resolution(d) if result == "unresolved at this n" else "",
        "" if d["seed_variance"] else "one training seed a side: the CI covers scenes only",
    )


def latency_samples(data: RunData, row: str, suite: str) -> np.ndarray:
    """Every latency sample (ms) of `row` on `suite`, all seeds together."""
    return np.array([v for r in data.runs(row, suite) for v in r.metrics["latency"]["samples_ms"]], dtype=np.float64)


def speed_claim(data: RunData, n_boot: int, seed: int = 0, suite: str = "default") -> Claim:
    """GMP's Freq ≥ 18× Diffusion Policy's (DDPM-100), from latency samples of the same runtime:
    the ratio of medians with a bootstrap CI resampling each side's timed calls."""
    claim, paper = "GMP Freq ≥ 18× Diffusion Policy's (DDPM-100)", f"18.6 vs 1.01 Hz ({PAPER_FREQ_RATIO:.1f}×)"
    gmp, dp = latency_samples(data, "gmp", suite), latency_samples(data, "diffusion", suite)
    if not len(gmp) or not len(dp):
        return Claim(claim, paper, "not run", None, "–", "–", "not run in this profile")
    rng = np.random.default_rng(seed)
    ratio = float(np.median(dp) / np.median(gmp))
    boots = np.median(dp[rng.integers(0, len(dp), (n_boot, len(dp)))], axis=1) / np.median(
        gmp[rng.integers(0, len(gmp), (n_boot, len(gmp)))], axis=1
    )
    low, high = float(np.quantile(boots, 0.025)), float(np.quantile(boots, 0.975))
    result = "reproduces" if low >= 18.0 else "does not reproduce" if high < 18.0 else "unresolved at this n"
    return Claim(
        claim,
        paper,
        f"{ratio:.1f}× ({1000 / np.median(gmp):.1f} vs {1000 / np.median(dp):.2f} Hz)",
        (low, high),
        f"{len(gmp)} vs {len(dp)} timed calls",
        "–",
        result,
        note="both in eager PyTorch, 1 thread, batch 1, warm, each in its own evaluation stage; the strike rendering (IK) is inside both calls",
    )


def scaling_claim(data: RunData, n_boot: int, baseline: str = "bc_resnet", seed: int = 0) -> Claim:
    """More data helps GMP more than `baseline`: (Acc at 100 % − Acc at the smallest share) of GMP minus
    the same for the baseline, scenes resampled (the data-scaling runs have one training seed)."""
    claim, paper = f"More data helps GMP more than {LABEL_OF.get(baseline, baseline)}", "stated in the text"
    points = {(p.policy, p.percent): p for p in data.scaling}
    shares = sorted({p.percent for p in data.scaling})
    if not shares or any((policy, share) not in points for policy in ("gmp", baseline) for share in (shares[0], 100)):
        return Claim(claim, paper, "not run", None, "–", "–", "not run in this profile")
    low_share = shares[0]

    def gains(idx: np.ndarray | None) -> np.ndarray:
        out = []
        for policy in ("gmp", baseline):
            acc = []
            for share in (100, low_share):
                trials = points[(policy, share)].trials
                a = np.array([t.acc_a for t in trials], dtype=np.float64)
                t = np.array([t.acc_t for t in trials], dtype=np.float64)
                if idx is not None:
                    a, t = a[idx], t[idx]
                acc.append(a.mean(axis=-1) * t.mean(axis=-1))
            out.append(acc[0] - acc[1])
        return out[0] - out[1]

    n = min(len(points[k].trials) for k in points)
    value = float(gains(None))
    boots = gains(np.random.default_rng(seed).integers(0, n, (n_boot, n)))
    ci = (float(np.quantile(boots, 0.025)), float(np.quantile(boots, 0.975)))
    return Claim(
        claim,
        paper,
        f"gain difference {value:+.3f} ({low_share} % → 100 %)",
        ci,
        f"{n} scenes × seed {{{points[('gmp', 100)].seed}}}",
        "–",
        verdict(ci),
        note="one training seed a point: the CI covers scenes only",
    )


def cocreation_claims(data: RunData) -> list[Claim]:
    """The study's own claim rows (`cocreation.claims`, in summary.json), if any."""
    out = []
    for c in (data.cocreate or {}).get("claims", []):
        out.append(
            Claim(
                c["claim"],
                c["paper"],
                f"Δ {c['mean']:+.1f}",
                tuple(c["ci95"]),
                f"{c['n_pairs']} paired sessions × planners",
                "–",
                verdict(c["ci95"]),
                note=c["source"],
            )
        )
    return out


def claims_table(data: RunData, n_boot: int) -> list[Claim]:
    """The paper's claims, each judged on this pipeline's runs (differences with seed-and-scene CIs, the speed
    ratio, the ablations, data scaling)."""
    rows = [difference_claim(data, "GMP Acc > Diffusion Policy Acc", "0.69 vs 0.56", "gmp", "diffusion", "default", n_boot)]
    for key, paper in (
        ("bc_resnet", "0.69 vs 0.51"),
        ("bc_tokens", "0.69 vs 0.47"),
        ("gp2e", "0.69 vs 0.44 (ManiSkill2-1st)"),
        ("act", "not in the paper"),
    ):
        rows.append(difference_claim(data, f"GMP Acc > {LABEL_OF[key]} Acc", paper, "gmp", key, "default", n_boot))
    rows.append(speed_claim(data, n_boot))
    for key, name, paper in (
        ("gmp_no_swin", "Swin stage", "ΔAcc 0.32"),
        ("gmp_no_densenet", "DenseNet block", "ΔAcc 0.27"),
        ("gmp_no_gsa", "GSA", "ΔAcc 0.21"),
        ("gmp_mse", "mixture head (MSE instead)", "ΔAcc 0.16"),
    ):
        rows.append(difference_claim(data, f"Removing the {name} lowers Acc", paper, "gmp", key, "ablation", n_boot))
    rows.append(scaling_claim(data, n_boot))
    return rows + cocreation_claims(data)
