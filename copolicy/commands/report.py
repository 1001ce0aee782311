"""`copolicy report`: report.md, self-contained report.html and figures/ from the pipeline's runs,
plus DVC metrics (headline numbers) and plot tables."""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, positive_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy report`."""
    p = sub.add_parser(
        "report",
        help="write the paper's tables and figures from this pipeline's runs",
        description="Reads runs/eval, runs/cocreate and runs/train; writes <out>/report.md, <out>/report.html (images embedded) "
        "and <out>/figures/*.png, and the DVC metrics/plots files.",
    )
    p.add_argument("--eval", type=Path, default=Path("runs/eval"))
    p.add_argument("--cocreate", type=Path, default=Path("runs/cocreate"))
    p.add_argument("--train", type=Path, default=Path("runs/train"))
    p.add_argument(
        "--timing",
        type=Path,
        default=Path("runs/timing/train"),
        help="`copolicy train --timing` files, <policy>/<seed>.json (wall time column)",
    )
    p.add_argument(
        "--ladder", type=Path, default=Path("runs/ladder"), help="`copolicy diagnose ladder` output (section skipped when absent)"
    )
    p.add_argument(
        "--perception",
        type=Path,
        default=Path("runs/diagnose/perception"),
        help="`copolicy diagnose perception` outputs, one folder a policy (section skipped when absent)",
    )
    p.add_argument("--scaling", type=Path, default=Path("runs/eval_scaling"), help="the data-scaling evaluations (params data_scaling)")
    p.add_argument(
        "--dataset", type=Path, default=Path("datasets/chime"), help="the LeRobot dataset (its meta/splits.json counts the demonstrations)"
    )
    p.add_argument("--out", type=Path, default=Path("evaluation/reports"))
    p.add_argument("--metrics", type=Path, default=Path("evaluation/report_metrics.json"))
    p.add_argument("--plots", type=Path, default=Path("evaluation/report_plots"))
    p.add_argument("--bootstrap", type=positive_int, help="bootstrap resamples for the CIs (default: params evaluate.bootstrap)")
    add_params_options(p)
    add_force_option(p)
    p.set_defaults(handler=run)


def _csv(path: Path, fieldnames: list[str], rows: list[dict]) -> None:
    from infra.atomic import atomic_open

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fieldnames)
    writer.writeheader()
    writer.writerows(rows)
    with atomic_open(path, "w") as handle:
        handle.write(buffer.getvalue())


def headline_metrics(data, n_boot: int) -> dict:
    """The report's headline numbers as DVC metrics: each striking row, GMP's differences, the ablations, scaling
    and each claim's verdict."""
    from evaluation.reporting.claims import claims_table
    from evaluation.reporting.tables import ablation_table, gmp_differences, scaling_table, striking_table

    out = {"striking": {}, "ablation": {}, "cocreate": {}, "data_scaling": {}}
    out["claims"] = {
        c.claim: {"verdict": c.verdict, "measured": c.measured, "ci95": [round(v, 4) for v in c.ci95] if c.ci95 else None}
        for c in claims_table(data, n_boot)
    }
    deltas = gmp_differences(data, "default", n_boot)
    for r in striking_table(data, "default", n_boot):
        if r.metrics is not None:
            d = deltas.get(r.row)
            out["striking"][r.row] = {
                "acc_a": round(r.metrics["acc_a"]["mean"], 4),
                "acc_t": round(r.metrics["acc_t"]["mean"], 4),
                "acc": round(r.metrics["acc"]["mean"], 4),
                "freq_hz": round(r.freq_hz, 2),
                "n": r.metrics["n"],
                **({"gmp_minus_acc": round(d["mean"], 4), "gmp_minus_acc_ci95": [round(v, 4) for v in d["ci95"]]} if d is not None else {}),
            }
    for _, r, delta in ablation_table(data, n_boot):
        if r is not None:
            out["ablation"][r.row] = {
                "acc": round(r.metrics["acc"]["mean"], 4),
                "n": r.metrics["n"],
                **(
                    {"delta_acc": round(delta["mean"], 4), "delta_acc_ci95": [round(v, 4) for v in delta["ci95"]]}
                    if delta is not None
                    else {}
                ),
            }
    for r in scaling_table(data, n_boot):
        out["data_scaling"][f"{r['policy']}.{r['percent']}pct"] = {
            "demos": r["demos"],
            "acc_a": round(r["metrics"]["acc_a"]["mean"], 4),
            "acc": round(r["metrics"]["acc"]["mean"], 4),
            "n": r["metrics"]["n"],
        }
    for a in (data.cocreate or {}).get("averages", []):
        out["cocreate"][f"{a['policy']}.{a['planner']}.{a['kind']}_avg_proxy"] = round(a["mean"], 2)
    checks = ((data.cocreate or {}).get("validity") or {}).get("checks", [])
    if checks:
        out["cocreate"]["validity_checks_passed"] = f"{sum(c['passed'] for c in checks)}/{len(checks)}"
    return out


def run(args: argparse.Namespace) -> int:
    """`copolicy report`: report.md, report.html and the figures into --out, the DVC metrics and plots files
    beside them."""
    from copolicy.params import params_from_args
    from evaluation.reporting.collect import read_all
    from evaluation.reporting.render import build, to_html, to_markdown
    from infra.atomic import atomic_open, atomic_write_json
    from infra.outputs import atomic_output

    params = params_from_args(args)
    n_boot = args.bootstrap or params.evaluate.bootstrap
    data = read_all(
        args.eval,
        args.cocreate,
        args.train,
        args.ladder,
        args.scaling,
        args.dataset / "meta" / "splits.json",
        params.data_scaling,
        args.perception,
        args.timing,
    )
    inputs = [args.eval, args.cocreate, args.train, args.timing, args.ladder, args.perception, args.scaling, args.dataset]
    title = "Co-policy: reproduced tables and figures"
    preamble = [
        f"Profile `{params.profile}`. Every number below comes from this pipeline's runs (`dvc repro`); nothing is copied from the paper. "
        "π0.5 and GR00T are listed as not run: their pretrained weights cannot be obtained offline."
    ]
    with atomic_output(args.out, "report", inputs=inputs, force=args.force) as staging:
        sections = build(data, staging / "figures", n_boot, params.profile)
        with atomic_open(staging / "report.md", "w") as handle:
            handle.write(to_markdown(sections, title, preamble))
        with atomic_open(staging / "report.html", "w") as handle:
            handle.write(to_html(sections, title, preamble))
    metrics = headline_metrics(data, n_boot)
    atomic_write_json(args.metrics, metrics)
    args.plots.mkdir(parents=True, exist_ok=True)
    columns = ["acc_a", "acc_t", "acc", "freq_hz", "n"]
    _csv(
        args.plots / "striking.csv",
        ["policy", *columns],
        [{"policy": k, **{c: v[c] for c in columns}} for k, v in metrics["striking"].items()],
    )
    _csv(
        args.plots / "training_curves.csv",
        ["policy", "seed", "step", "train_loss", "val_loss"],
        [
            {"policy": p, "seed": s, "step": int(r["step"]), "train_loss": float(r["train_loss"]), "val_loss": r.get("val_loss") or ""}
            for p, by_seed in data.curves.items()
            for s, rows in by_seed.items()
            for r in rows
        ],
    )
    figures = sorted(p.name for p in (args.out / "figures").glob("*.png"))
    print(f"report: {len(sections)} sections, {len(figures)} figures -> {args.out}/report.md, {args.out}/report.html")
    return 0
