"""`copolicy ratings import / summary / links / serve`: the listening study's tables and page."""

from __future__ import annotations

import argparse
from pathlib import Path

from copolicy.options import port_number

DEFAULT_STUDY = Path("datasets/ratings")
REFERENCE, ANCHOR = "control:planned_clean", "control:flail"  # the hidden reference and low anchor of a cocreate study


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy ratings import`, `summary`, `links` and `serve`."""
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
    links = rsub.add_parser("links", help="print each rater's personal link (secret: send each rater only their own)")
    links.add_argument("--study", type=Path, default=DEFAULT_STUDY)
    links.add_argument("--base-url", default="http://127.0.0.1:8766", help="where the page is served")
    links.set_defaults(handler=run_links)
    serve = rsub.add_parser(
        "serve",
        help="the rating page for human raters (local web server)",
        description="Each rater opens their personal link (`copolicy ratings links`), hears their blinded clips in their assigned "
        "order, plays each to its end and scores the clip's axes 0-100; submissions are validated like `ratings import` and written "
        "atomically under a lock shared with `ratings import`; sessions survive a restart and end at logout. "
        "Binds 127.0.0.1 unless --host says otherwise. The condition key is never read.",
    )
    serve.add_argument("--study", type=Path, default=DEFAULT_STUDY)
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=port_number, default=8766)
    serve.set_defaults(handler=run_serve)


def run_import(args: argparse.Namespace) -> int:
    """`copolicy ratings import`: a rater's CSV into a study (checked, appended atomically)."""
    from cocreation.ratings.study import import_csv

    n = import_csv(args.study, args.csv)
    print(f"ratings: imported {n} ratings from {args.csv} into {args.study}")
    return 0


def run_summary(args: argparse.Namespace) -> int:
    """`copolicy ratings summary`: the study's ratings per condition and axis with 95% CIs."""
    from cocreation.ratings.aggregate import agreement_per_axis, rater_screen, summarize

    for cell in summarize(args.study):
        print(
            f"{cell.condition:<28s} {cell.axis:<16s} {cell.mean:6.1f} [{cell.ci_low:5.1f}, {cell.ci_high:5.1f}]  n={cell.n_ratings} ({cell.n_clips} clips, {cell.n_raters} raters)"
        )
    for human, label in ((True, "human raters"), (False, "computational raters (proxy)")):
        try:
            agreement = agreement_per_axis(args.study, human=human)
        except ValueError as exc:  # e.g. one rater so far: no clip is rated twice
            print(f"agreement, {label}: not available yet ({exc})")
            continue
        for axis, alpha in agreement.items():
            print(f"agreement, {label}: {axis:<16s} Krippendorff alpha (interval) {alpha:.3f}")
    for row in rater_screen(args.study, REFERENCE, ANCHOR):
        verdict = "passes" if row["passed"] else "FLAGGED (kept)"
        print(f"screen {row['rater_id']}: hidden reference {row['reference']:.1f} vs low anchor {row['anchor']:.1f}: {verdict}")
    return 0


def run_links(args: argparse.Namespace) -> int:
    """`copolicy ratings links`: each rater's personal link to the rating page."""
    from cocreation.ratings.web import rater_links

    for rater, url in rater_links(args.study, args.base_url).items():
        print(f"{rater}\t{url}")
    return 0


def run_serve(args: argparse.Namespace) -> int:
    """`copolicy ratings serve`: the blinded rating page until interrupted."""
    from cocreation.ratings.web import make_server
    from infra.serving import serve_until_interrupted

    server = make_server(args.study, args.host, args.port)
    print(
        f"ratings serve: http://{args.host}:{server.port}/ — each rater's link: copolicy ratings links --study {args.study} "
        f"--base-url http://{args.host}:{server.port}"
    )
    return serve_until_interrupted(server, f"ratings serve: {args.study}")
