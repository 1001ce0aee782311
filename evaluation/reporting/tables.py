"""Table rows (plain data) for the report; every cell carries its n, seed set and 95% CI.

Striking, ablation, generalisation and scaling cells come from `evaluation.seed_stats`: their CIs
resample training seeds and scenes, and each carries its per-seed values."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evaluation.errors import LABELS
from evaluation.metrics import trial_breakdown
from evaluation.reporting.collect import RunData
from evaluation.seed_stats import method_summary, paired_difference, seed_scene
from evaluation.trial_row import TrialRow

NOT_RUN = {
    "pi0.5": "π0.5: not run — needs pretrained VLA weights (openpi), unreachable offline; no substitute is reported",
    "gr00t": "GR00T: not run — needs pretrained GR00T N1 weights, unreachable offline; no substitute is reported",
}
# The striking table's rows in their fixed order: GMP first, then the baselines, then the
# representation ablation and the references (the scripted expert follows).
MAIN_ROWS = (
    ("gmp", "Co-policy GMP (ours; mixture expectation)"),
    ("gmp_mode", "Co-policy GMP, most likely component (the same checkpoints)"),
    ("diffusion", "Diffusion Policy (DDPM-100)"),
    ("diffusion_ddim10", "Diffusion Policy (DDIM-10)"),
    ("act", "ACT"),
    ("bc_resnet", "BC (RH20T-style)"),
    ("bc_tokens", "DROID-adapted BC"),
    ("gp2e", "ManiSkill2-1st (GP2E recipe)"),
    ("diffusion_joints", "Diffusion Policy over the dense joint segment (representation ablation)"),
)
BASELINES = ("diffusion", "diffusion_ddim10", "act", "bc_resnet", "bc_tokens", "gp2e")
# flags: Swin stream, DenseNet stream, GSA, mixture head, task-space strike action (False = the dense joint segment)
ABLATION_ROWS = (
    ("gmp", (True, True, True, True, True)),
    ("gmp_no_swin", (False, True, True, True, True)),
    ("gmp_no_densenet", (True, False, True, True, True)),
    ("gmp_no_gsa", (True, True, False, True, True)),
    ("gmp_mse", (True, True, True, False, True)),
    ("gmp_joints", (True, True, True, True, False)),
)
PLANNER_LABELS = {"unanchored": "unanchored (Qwen-vl role)", "anchored": "anchored (F-Qwen role)"}
LABEL_OF = dict(MAIN_ROWS) | {"expert": "scripted expert (ground truth, reference)"}


@dataclass(frozen=True)
class StrikeRow:
    """One method's striking cell: row key, label, pooled metrics (None: not run), seeds, Freq (Hz), median
    latency (ms) and a note."""

    row: str
    label: str
    metrics: dict | None  # pooled striking_metrics, None = not run
    seeds: tuple[int, ...]
    freq_hz: float | None
    latency_ms: float | None
    note: str = ""


def _seeded_trials(data: RunData, row: str, suite: str) -> list[TrialRow]:
    """Every trial of `row` on `suite`, all its training seeds together (each trial carries its own)."""
    return [t for r in data.runs(row, suite) for t in r.trials]


def method_metrics(rows: list[TrialRow], n_boot: int) -> dict:
    """`trial_breakdown` of the rows with the seed-and-scene summary (`method_summary`: Acc_a,
    Acc_t, Acc, acc_trial_mean with CIs over seeds and scenes, n_seeds, per_seed)."""
    return {**trial_breakdown(rows), **method_summary(seed_scene(rows), n_boot)}


def pooled(data: RunData, row: str, suite: str, n_boot: int) -> StrikeRow | None:
    """`row` on `suite` over all its seeds (`method_metrics`) with its latency; None when it was not run."""
    runs = data.runs(row, suite)
    if not runs:
        return None
    samples = [v for r in runs for v in r.metrics["latency"]["samples_ms"]]
    median = float(np.median(samples))
    seeds = tuple(sorted(r.seed for r in runs if r.seed is not None))
    return StrikeRow(row, LABEL_OF.get(row, row), method_metrics(_seeded_trials(data, row, suite), n_boot), seeds, 1000.0 / median, median)


def striking_table(data: RunData, suite: str, n_boot: int) -> list[StrikeRow]:
    """The main rows of the striking table on `suite`, a placeholder row for each method not run."""
    rows = []
    for key, label in MAIN_ROWS:
        r = pooled(data, key, suite, n_boot)
        rows.append(r if r is not None else StrikeRow(key, label, None, (), None, None, "not evaluated in this run"))
        if key == "gp2e":
            rows += [
                StrikeRow("pi0.5", "π0.5", None, (), None, None, NOT_RUN["pi0.5"]),
                StrikeRow("gr00t", "GR00T", None, (), None, None, NOT_RUN["gr00t"]),
            ]
    expert = pooled(data, "expert", suite, n_boot)
    if expert is not None:
        rows.append(expert)
    return rows


def difference(data: RunData, a: str, b: str, suite: str, n_boot: int) -> dict | None:
    """Acc(a) - Acc(b) on `suite` (`paired_difference`: scenes paired, each row's training seeds
    resampled on their own; P(a > b); the design that would resolve it), None if either row is missing."""
    rows_a, rows_b = _seeded_trials(data, a, suite), _seeded_trials(data, b, suite)
    if not rows_a or not rows_b:
        return None
    try:
        return paired_difference(seed_scene(rows_a), seed_scene(rows_b), n_boot)
    except ValueError:  # no scene in common
        return None


def gmp_differences(data: RunData, suite: str, n_boot: int) -> dict[str, dict]:
    """Per striking row: ΔAcc = Acc(GMP) − Acc(row) (`difference`); rows without a shared scene are left out."""
    out = {}
    for key in [k for k, _ in MAIN_ROWS if k != "gmp"]:
        d = difference(data, "gmp", key, suite, n_boot)
        if d is not None:
            out[key] = d
    return out


def ablation_table(data: RunData, n_boot: int) -> list[tuple[tuple[bool, ...], StrikeRow | None, dict | None]]:
    """(component flags, the variant's pooled row, ΔAcc = Acc(full GMP) − Acc(variant) on the
    scenes both ran, seeds resampled on each side; None = not run)."""
    out = []
    for key, flags in ABLATION_ROWS:
        r = pooled(data, key, "ablation", n_boot)
        delta = difference(data, "gmp", key, "ablation", n_boot) if r is not None and key != "gmp" else None
        out.append((flags, r, delta))
    return out


def generalisation_table(data: RunData, n_boot: int) -> tuple[list[str], list[tuple[str, dict[str, dict], tuple[int, ...]]]]:
    """(group names, [(row label, group -> metrics, seeds)])."""
    groups: list[str] = []
    rows = []
    for key in [k for k, _ in MAIN_ROWS] + ["expert"]:
        trials = _seeded_trials(data, key, "generalisation")
        if not trials:
            continue
        names = list(dict.fromkeys(t.group for t in trials))
        groups = groups or names
        rows.append(
            (
                LABEL_OF.get(key, key),
                {g: method_metrics([t for t in trials if t.group == g], n_boot) for g in names},
                tuple(sorted(r.seed for r in data.runs(key, "generalisation") if r.seed is not None)),
            )
        )
    return groups, rows


def error_table(data: RunData, suite: str, n_boot: int) -> list[tuple[str, dict[str, int], int]]:
    """(label, error-label counts, n) of each method run on `suite`."""
    out = []
    for r in striking_table(data, suite, n_boot):
        if r.metrics is not None:
            out.append((r.label, r.metrics["labels"], r.metrics["n"]))
    return out


def cocreation_table(data: RunData) -> list[dict]:
    """Rows policy x planner with semantic (intent, novelty, coherence, AVG) and concerto
    (complementarity, novelty, coherence, AVG) cells: mean, CI, n ratings."""
    if data.cocreate is None:
        return []
    cells = {(c["policy"], c["planner"], c["kind"], c["axis"]): c for c in data.cocreate["cells"]}
    cells.update({(a["policy"], a["planner"], a["kind"], "AVG"): a for a in data.cocreate["averages"]})
    policies = list(dict.fromkeys(a["policy"] for a in data.cocreate["averages"]))
    planners = [p for p in ("unanchored", "anchored") if any(a["planner"] == p for a in data.cocreate["averages"])]
    rows = []
    for policy in policies:
        for planner in planners:
            rows.append(
                {
                    "policy": policy,
                    "planner": planner,
                    "semantic": [cells.get((policy, planner, "semantic", axis)) for axis in ("intent", "novelty", "coherence", "AVG")],
                    "concerto": [
                        cells.get((policy, planner, "concerto", axis)) for axis in ("complementarity", "novelty", "coherence", "AVG")
                    ],
                }
            )
    return rows


def _mean_timing(runs: list[dict], key: str) -> float | None:
    """Mean of `timing[key]` over the runs; None unless every run has one (a run without a timing
    file, or resumed with no steps left, has none)."""
    values = [(r.get("timing") or {}).get(key) for r in runs]
    return None if any(v is None for v in values) else float(np.mean(values))


def training_table(data: RunData) -> list[dict]:
    """Per policy: seeds, steps, batch, parameters, mean wall time (s) and samples/s from the timing files, and
    the final validation loss (mean, sd)."""
    out = []
    for policy, runs in data.training.items():
        vals = [r["final_val_loss"] for r in runs if r.get("final_val_loss") is not None]
        out.append(
            {
                "policy": policy,
                "seeds": sorted(r["seed"] for r in runs),
                "steps": runs[0]["steps"],
                "batch_size": runs[0]["batch_size"],
                "parameters": runs[0]["parameters"],
                "wall_s": _mean_timing(runs, "wall_s"),
                "samples_per_s": _mean_timing(runs, "samples_per_s"),
                "val_loss_mean": float(np.mean(vals)) if vals else None,
                "val_loss_sd": float(np.std(vals)) if vals else None,
                "stages": runs[0].get("stages", ["train"]),
            }
        )
    return out


def scaling_table(data: RunData, n_boot: int) -> list[dict]:
    """The data-scaling curve: per policy and demonstration count, striking metrics with CIs
    (keys policy, label, percent, demos, seed, suite, metrics), ascending demos within a policy."""
    return [
        {
            "policy": p.policy,
            "label": LABEL_OF.get(p.policy, p.policy),
            "percent": p.percent,
            "demos": p.demos,
            "seed": p.seed,
            "suite": p.suite,
            "metrics": method_metrics(p.trials, n_boot),
        }
        for p in sorted(data.scaling, key=lambda p: (p.policy, p.demos))
    ]


def label_counts(metrics: dict) -> str:
    """The error labels of `metrics` as "label count (share %)"."""
    n = metrics["n"]
    return ", ".join(f"{k} {metrics['labels'][k]} ({100 * metrics['labels'][k] / n:.0f}%)" for k in LABELS)


def perception_rows(result: dict) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of a `copolicy diagnose perception` result: one row a suite group."""
    header = [
        "group",
        "layout",
        "n",
        "aims at target",
        "probe finds target",
        "probe error (mm)",
        "touch error (mm)",
        "aimed / saw, missed / not seen",
    ]
    rows = []
    for group, g in result["groups"].items():
        v, touch, probe = g["verdicts"], g["touch_error_mm_median"], g["probe_error_mm_median"]
        rows.append(
            [
                group,
                "trained family" if g["trained_layout"] else "held out",
                str(g["n"]),
                f"{g['aimed']:.2f}",
                f"{g['probe_finds_target']:.2f}",
                "–" if probe is None else f"{probe:.1f}",
                f"{touch:.1f}" if touch < 1000 else "> 1000",  # a strike off the rack by metres: the head's output left its range
                f"{v['aimed']} / {v['saw_missed']} / {v['not_seen']}",
            ]
        )
    return header, rows
