"""`copolicy anchors build` and `copolicy anchors query`."""

from __future__ import annotations

import argparse
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, positive_int, positive_number

DEFAULT_BANK = Path("datasets/anchors")


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy anchors build` and `copolicy anchors query`."""
    p = sub.add_parser("anchors", help="build or query the semantic anchor bank")
    asub = p.add_subparsers(dest="anchors_command", required=True, metavar="ACTION")
    b = asub.add_parser(
        "build",
        help="build the anchor bank from corpus melodies",
        description=(
            "Draw opening phrases of real tunes (music21's Ryan's Mammoth and Essen collections), fit them onto "
            "the rack, label style, tempo (quarter-note BPM) and metre, render score images, tag playability "
            "against the rack and the arms' tempo limit, write the expected structured plan, and embed each "
            "anchor's text with MiniLM (384-d) for retrieval."
        ),
    )
    b.add_argument("--out", type=Path, default=DEFAULT_BANK)
    add_params_options(b)
    add_force_option(b)
    b.add_argument("--count", type=positive_int, help="number of anchors (default: params anchors.count)")
    b.add_argument("--no-progress", action="store_true")
    b.set_defaults(handler=run_build)
    q = asub.add_parser("query", help="print the top-k anchors for a text query with their scores")
    q.add_argument("text")
    q.add_argument("-k", type=positive_int, default=3)
    q.add_argument("--bank", type=Path, default=DEFAULT_BANK)
    q.add_argument("--tempo", type=positive_number, help="explicit tempo (BPM) for the tempo term; default parsed from the text")
    q.add_argument("--meter", help="explicit metre, e.g. 3/4; default parsed from the text")
    q.set_defaults(handler=run_query)


def run_build(args: argparse.Namespace) -> int:
    """`copolicy anchors build`: the anchor bank for the params' instrument into --out."""
    from dataclasses import replace

    from cocreation.anchors.bank import build_bank
    from copolicy.params import params_from_args

    params = params_from_args(args)
    config = params.anchors if args.count is None else replace(params.anchors, count=args.count)
    stats = build_bank(args.out, params.world.rack.notes, config, progress=not args.no_progress, force=args.force)
    styles = ", ".join(f"{k} {v}" for k, v in stats["styles"].items())
    print(
        f"anchors: {stats['count']} anchors ({styles}) from {stats['tunes_read']} corpus tunes, {stats['handmade']} hand-made, in {stats['seconds']:.1f} s -> {args.out}"
    )
    return 0


def run_query(args: argparse.Namespace) -> int:
    """`copolicy anchors query`: the bank's best anchors for an instruction, printed."""
    from cocreation.anchors.bank import AnchorBank
    from copolicy.params import params_from_args

    bank = AnchorBank.load(args.bank, params_from_args(args).anchors)
    for score, row in bank.query(args.text, args.k, args.tempo, args.meter):
        print(
            f"{score:.3f}  {row['anchor_id']}  {row['style']:<10s} {row['tempo_bpm']:.0f} bpm {row['meter']:<5s} {row['key']:<10s} seed {' '.join(row['seed_notes'])}  [{row['title'][:40]}]"
        )
    return 0
