"""`copolicy ratings import` and `copolicy ratings summary`."""

from __future__ import annotations

import argparse
from pathlib import Path

DEFAULT_STUDY = Path("datasets/ratings")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ratings", help="import and summarise listening-study ratings")
    rsub = p.add_subparsers(dest="ratings_command", required=True, metavar="ACTION")
    imp = rsub.add_parser(
        "import",
        help="validate and append human ratings from a CSV",
        description="CSV columns: rater_id, clip_id, axis (intent|novelty|coherence|complementarity), score (0-100), time (ISO 8601). "
        "Unknown clip or rater, unassigned clip, bad axis, out-of-range score or a duplicate rejects the whole file.",
    )
    imp.add_argument("csv", type=Path)
    imp.add_argument("--study", type=Path, default=DEFAULT_STUDY)
    imp.set_defaults(handler=run_import)
    summ = rsub.add_parser("summary", help="per condition x axis mean, bootstrap 95%% CI and Krippendorff's alpha")
    summ.add_argument("--study", type=Path, default=DEFAULT_STUDY)
    summ.set_defaults(handler=run_summary)


def run_import(args: argparse.Namespace) -> int:
    from pipeline.ratings.study import import_csv

    n = import_csv(args.study, args.csv)
    print(f"ratings: imported {n} ratings from {args.csv} into {args.study}")
    return 0


def run_summary(args: argparse.Namespace) -> int:
    from pipeline.ratings.aggregate import agreement_per_axis, summarize

    for cell in summarize(args.study):
        print(f"{cell.condition:<28s} {cell.axis:<16s} {cell.mean:6.1f} [{cell.ci_low:5.1f}, {cell.ci_high:5.1f}]  n={cell.n_ratings} ({cell.n_clips} clips, {cell.n_raters} raters)")
    for axis, alpha in agreement_per_axis(args.study).items():
        print(f"agreement {axis:<16s} Krippendorff alpha (interval) {alpha:.3f}")
    return 0
