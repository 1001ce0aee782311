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
    serve = rsub.add_parser(
        "serve",
        help="the rating page for human raters (local web server)",
        description="Raters log in with their rater id, hear their blinded clips in their assigned order and score each axis 0-100; "
        "submissions are validated like `ratings import` and written atomically; a rater resumes where they stopped. "
        "Binds 127.0.0.1 unless --host says otherwise. The condition key is never read.",
    )
    serve.add_argument("--study", type=Path, default=DEFAULT_STUDY)
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8766)
    serve.set_defaults(handler=run_serve)


def run_import(args: argparse.Namespace) -> int:
    from pipeline.ratings.study import import_csv

    n = import_csv(args.study, args.csv)
    print(f"ratings: imported {n} ratings from {args.csv} into {args.study}")
    return 0


def run_summary(args: argparse.Namespace) -> int:
    from pipeline.ratings.aggregate import agreement_per_axis, summarize

    for cell in summarize(args.study):
        print(
            f"{cell.condition:<28s} {cell.axis:<16s} {cell.mean:6.1f} [{cell.ci_low:5.1f}, {cell.ci_high:5.1f}]  n={cell.n_ratings} ({cell.n_clips} clips, {cell.n_raters} raters)"
        )
    try:
        agreement = agreement_per_axis(args.study)
    except ValueError as exc:  # e.g. one rater so far: no clip is rated twice
        print(f"agreement: not available yet ({exc})")
        return 0
    for axis, alpha in agreement.items():
        print(f"agreement {axis:<16s} Krippendorff alpha (interval) {alpha:.3f}")
    return 0


def run_serve(args: argparse.Namespace) -> int:
    from pipeline.ratings.web import make_server
    from pipeline.serving import serve_until_interrupted

    return serve_until_interrupted(make_server(args.study, args.host, args.port), f"ratings serve: {args.study}")
