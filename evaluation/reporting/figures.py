"""Report figures (PNG, matplotlib Agg). Each function writes one file and returns its path."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from evaluation.errors import LABELS  # noqa: E402
from evaluation.reporting.tables import PLANNER_LABELS, StrikeRow  # noqa: E402

PROXY = "computational raters (proxy)"
MODES = ("front", "swing_left", "swing_right", "high", "low", "tap", "no_contact")


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return path


def cocreation_heatmaps(rows: list[dict], labels: dict[str, str], path: Path) -> Path:
    """Semantic and Concerto averages per policy x planner as two heatmaps (proxy listeners)."""
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    fig, axes = plt.subplots(1, 2, figsize=(11, 0.55 * len(policies) + 2.2), layout="constrained")
    for ax, (kind, title) in zip(axes, (("semantic", "Semantic AVG"), ("concerto", "Concerto AVG"))):
        grid = np.full((len(policies), len(planners)), np.nan)
        for r in rows:
            cell = r[kind][3]
            if cell is not None:
                grid[policies.index(r["policy"]), planners.index(r["planner"])] = cell["mean"]
        im = ax.imshow(grid, cmap="viridis", vmin=0, vmax=100, aspect="auto")
        for i in range(len(policies)):
            for j in range(len(planners)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.1f}", ha="center", va="center", color="white" if grid[i, j] < 60 else "black")
        ax.set_xticks(range(len(planners)), [PLANNER_LABELS.get(p, p).replace(" (", "\n(") for p in planners], fontsize=8)
        ax.set_yticks(range(len(policies)), [labels.get(p, p) for p in policies], fontsize=8)
        ax.set_title(f"{title} — {PROXY}", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.9, label="score 0-100")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return path


def planner_gain(rows: list[dict], labels: dict[str, str], path: Path) -> Path:
    """Anchored minus unanchored planner, per policy, on the semantic and the Concerto average (proxy listeners)."""
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    by = {(r["policy"], r["planner"]): r for r in rows}
    fig, ax = plt.subplots(figsize=(8, 3.5))
    width = 0.38
    for k, kind in enumerate(("semantic", "concerto")):
        gains = []
        for p in policies:
            a, u = by.get((p, "anchored")), by.get((p, "unanchored"))
            gains.append(a[kind][3]["mean"] - u[kind][3]["mean"] if a and u and a[kind][3] and u[kind][3] else np.nan)
        x = np.arange(len(policies)) + (k - 0.5) * width
        bars = ax.bar(
            x,
            gains,
            width,
            label=kind,
            color=["tab:orange" if g >= 0 else "tab:green" for g in gains],
            alpha=1.0 if k == 0 else 0.6,
            edgecolor="black",
            hatch="" if k == 0 else "//",
        )
        for b, g in zip(bars, gains):
            if np.isfinite(g):
                ax.annotate(f"{g:+.1f}", (b.get_x() + b.get_width() / 2, g), ha="center", va="bottom" if g >= 0 else "top", fontsize=7)
    ax.axhline(0, color="black", lw=0.8)
    ax.set_xticks(range(len(policies)), [labels.get(p, p) for p in policies], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("AVG(anchored) − AVG(unanchored)")
    ax.set_title(f"Planner-side gain per policy (solid: semantic, hatched: concerto) — {PROXY}", fontsize=9)
    return _save(fig, path)


def axis_radar(rows: list[dict], labels: dict[str, str], path: Path, planner: str = "anchored") -> Path:
    """Each policy's mean rating per axis under `planner` on one radar (proxy listeners)."""
    spokes = [
        ("semantic", 0, "Int"),
        ("semantic", 1, "Nov (sem)"),
        ("semantic", 2, "Coh (sem)"),
        ("concerto", 0, "Comp"),
        ("concerto", 1, "Nov (con)"),
        ("concerto", 2, "Coh (con)"),
    ]
    angles = np.linspace(0, 2 * np.pi, len(spokes), endpoint=False).tolist()
    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(111, polar=True)
    for r in (r for r in rows if r["planner"] == planner):
        values = [r[kind][i]["mean"] if r[kind][i] else np.nan for kind, i, _ in spokes]
        ax.plot(angles + angles[:1], values + values[:1], label=labels.get(r["policy"], r["policy"]))
    ax.set_xticks(angles, [s for _, _, s in spokes], fontsize=8)
    ax.set_ylim(0, 100)
    ax.set_title(f"Per-axis scores, {PLANNER_LABELS.get(planner, planner)} planner — {PROXY}", fontsize=9)
    ax.legend(loc="upper right", bbox_to_anchor=(1.45, 1.1), fontsize=7)
    return _save(fig, path)


def latency_label(row: StrikeRow, gmp_latency_ms: float | None) -> str:
    """A latency bar's label: 'ms (Hz)', and for a slower policy the GMP/method speed ratio."""
    label = f"{row.latency_ms:.1f} ms  ({row.freq_hz:.1f} Hz)"
    if gmp_latency_ms and row.row not in ("gmp", "expert") and row.latency_ms > gmp_latency_ms:
        label += f";  GMP {row.latency_ms / gmp_latency_ms:.1f}× faster"
    return label


def latency_bars(rows: list[StrikeRow], path: Path) -> Path:
    """Median post-command latency per row (log scale), each bar labelled by `latency_label`."""
    rows = [r for r in rows if r.latency_ms is not None]
    gmp = next((r.latency_ms for r in rows if r.row == "gmp"), None)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    y = np.arange(len(rows))
    ax.barh(
        y,
        [r.latency_ms for r in rows],
        color=["tab:red" if r.row == "gmp" else "tab:gray" if r.row == "expert" else "tab:blue" for r in rows],
    )
    for i, r in enumerate(rows):
        ax.text(r.latency_ms * 1.08, i, latency_label(r, gmp), va="center", fontsize=8)
    ax.set_xscale("log")
    ax.set_yticks(y, [r.label for r in rows], fontsize=8)
    ax.set_xlabel("post-command latency, median (ms, log scale); batch 1, warm, 1 thread")
    ax.set_xlim(left=min(1.0, min(r.latency_ms for r in rows) / 2), right=max(r.latency_ms for r in rows) * 8)
    return _save(fig, path)


def per_seed_striking(rows: list[StrikeRow], path: Path) -> Path:
    """Acc_a of each training seed (dots) beside the row's two-level 95 % CI (bar) and mean (tick)."""
    rows = [r for r in rows if r.metrics is not None]
    fig, ax = plt.subplots(figsize=(8, 0.45 * len(rows) + 1.2))
    for i, r in enumerate(rows):
        m = r.metrics
        low, high = m["acc_a"]["ci95"]
        colour = "tab:red" if r.row == "gmp" else "tab:gray" if r.row == "expert" else "tab:blue"
        ax.plot([low, high], [i, i], color=colour, lw=3, alpha=0.35, solid_capstyle="butt")
        ax.plot([m["acc_a"]["mean"]], [i], marker="|", color=colour, ms=14, mew=2)
        seeds = [p["acc_a"] for p in m["per_seed"]]
        ax.scatter(seeds, [i] * len(seeds), color=colour, s=18, zorder=3)
    ax.set_yticks(range(len(rows)), [r.label for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(-0.02, 1.02)
    ax.set_xlabel("Acc_a (suite default): dots = training seeds, bar = 95 % CI over seeds and scenes, tick = mean")
    return _save(fig, path)


def success_by_mode(rows: list[StrikeRow], path: Path) -> Path:
    """Realised strike modes and Acc_a per realised mode, one bar group a method."""
    rows = [r for r in rows if r.metrics is not None]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    width = 0.8 / max(len(rows), 1)
    for k, r in enumerate(rows):
        x = np.arange(len(MODES)) + (k - len(rows) / 2) * width
        counts = [r.metrics["realised_modes"].get(m, 0) for m in MODES]
        rate = [r.metrics["acc_a_by_realised_mode"].get(m, np.nan) for m in MODES]
        axes[0].bar(x, counts, width, label=r.label)
        axes[1].bar(x, rate, width, label=r.label)
    for ax, title in zip(axes, ("strikes per realised mode (count)", "Acc_a per realised mode")):
        ax.set_xticks(range(len(MODES)), MODES, rotation=25, fontsize=8)
        ax.set_title(title, fontsize=9)
    axes[1].set_ylim(0, 1.05)
    axes[1].legend(fontsize=6, loc="upper right")
    return _save(fig, path)


def error_breakdown(table: list[tuple[str, dict[str, int], int]], path: Path) -> Path:
    """Shares of the error labels (none, E_sem, E_vis, E_exec) per method as stacked bars."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    left = np.zeros(len(table))
    colors = {"none": "tab:green", "E_sem": "tab:purple", "E_vis": "tab:orange", "E_exec": "tab:red"}
    for label in LABELS:
        share = np.array([counts[label] / n for _, counts, n in table])
        ax.barh(range(len(table)), share, left=left, color=colors[label], label=label)
        left += share
    ax.set_yticks(range(len(table)), [name for name, _, _ in table], fontsize=8)
    ax.set_xlabel("share of trials")
    ax.legend(ncol=4, fontsize=8, loc="lower right")
    return _save(fig, path)


def training_curves(curves: dict[str, dict[int, list[dict]]], path: Path) -> Path:
    """Validation loss per policy (mean over seeds); the training loss where no val split exists."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    key = "val_loss" if any(r.get("val_loss") for by_seed in curves.values() for rows in by_seed.values() for r in rows) else "train_loss"
    for policy, by_seed in curves.items():
        series = [[(int(r["step"]), float(r[key])) for r in rows if r.get(key)] for rows in by_seed.values()]
        if series and all(series) and all(len(s) == len(series[0]) for s in series):
            ax.plot([p[0] for p in series[0]], np.mean([[p[1] for p in s] for s in series], axis=0), marker="o", ms=3, label=policy)
    ax.set_xlabel("step")
    ax.set_ylabel(f"{key.replace('_', ' ')} (mean over seeds; each policy's own loss)")
    if ax.lines:
        ax.legend(fontsize=7, ncol=3)
    return _save(fig, path)


def ladder_bars(rungs: list[dict], path: Path) -> Path:
    """Acc_a with its 95% CI per ladder rung (references grey, privileged hatched, policies blue)."""
    fig, ax = plt.subplots(figsize=(8, 0.38 * len(rungs) + 1.4))
    y = np.arange(len(rungs))[::-1]
    colours = {"reference": "0.6", "privileged": "tab:orange", "policy": "tab:blue"}
    for yi, r in zip(y, rungs):
        a = r["acc_a"]
        ax.barh(yi, a["mean"], color=colours.get(r["kind"], "tab:blue"), hatch="//" if r["kind"] == "privileged" else None)
        ax.errorbar(a["mean"], yi, xerr=[[a["mean"] - a["ci95"][0]], [a["ci95"][1] - a["mean"]]], color="k", capsize=3)
    ax.set_yticks(y, [r["rung"] for r in rungs])
    ax.set_xlim(0, 1.05)
    ax.set_xlabel("Acc_a (closed loop, validation suite)")
    ax.set_title("Learnability ladder (validation suite)")
    return _save(fig, path)


def data_scaling(rows: list[dict], path: Path) -> Path:
    """Acc_a and Acc (95% CI) against training demonstrations (log x), one line per policy."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, (key, title) in zip(axes, (("acc_a", "Acc_a"), ("acc", "Acc (Acc_a × Acc_t)"))):
        for label in dict.fromkeys(r["label"] for r in rows):
            mine = [r for r in rows if r["label"] == label]
            x = [r["demos"] for r in mine]
            y = np.array([r["metrics"][key]["mean"] for r in mine])
            low = np.array([r["metrics"][key]["ci95"][0] for r in mine])
            high = np.array([r["metrics"][key]["ci95"][1] for r in mine])
            ax.errorbar(x, y, yerr=[y - low, high - y], marker="o", capsize=3, label=label)
        ax.set_xscale("log")
        ax.set_xticks(sorted({r["demos"] for r in rows}), [str(d) for d in sorted({r["demos"] for r in rows})])
        ax.minorticks_off()
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("training demonstrations")
        ax.set_title(title, fontsize=9)
    axes[0].set_ylabel("mean [95% CI]")
    axes[0].legend(fontsize=8)
    return _save(fig, path)
