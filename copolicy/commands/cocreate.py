"""`copolicy cocreate`: planner x policy co-creation sessions and the (proxy) rating panel."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from copolicy.options import add_force_option, add_params_options


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy cocreate`."""
    p = sub.add_parser(
        "cocreate",
        help="co-creation study: every planner x policy performs every session; a blinded panel rates the heard clips",
        description="Plans each session with each planner, performs the response note by note with each policy in the simulator, "
        "records what is heard, builds a blinded randomised rating study and rates it with computational listeners "
        "(a PROXY for human experts; human ratings can be imported into out/study with `copolicy ratings import`).",
    )
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--bank", type=Path, default=Path("datasets/anchors"))
    p.add_argument("--sessions", help="built-in session set or a YAML/JSON file (default: params cocreate.sessions)")
    p.add_argument("--policies", help="comma-separated registry names and/or 'expert' (default: params cocreate.policies)")
    add_params_options(p)
    add_force_option(p)
    p.add_argument(
        "--summary-only", action="store_true", help="only recompute summary.json from out/study (after `copolicy ratings import`)"
    )
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """`copolicy cocreate`: the planner x policy study into --out, and its one-line summary."""
    from cocreation.study import resummarize, run_cocreate
    from copolicy.params import params_from_args

    params = params_from_args(args)
    config = params.cocreate
    if args.summary_only:
        summary = resummarize(args.out, config.bootstrap, config.panel_seed)
        print(f"cocreate: summary of {args.out}/study recomputed, rating sources {summary['sources']}")
        return 0
    if args.sessions:
        config = dataclasses.replace(config, sessions=args.sessions)
    if args.policies:
        config = dataclasses.replace(config, policies=tuple(p.strip() for p in args.policies.split(",") if p.strip()))
    summary = run_cocreate(
        config, params.world, params.teleop, params.evaluate.rollout, args.bank, params.anchors, args.out, not args.no_progress, args.force
    )
    best = max(summary["averages"], key=lambda a: a["mean"])
    print(
        f"cocreate: {len(summary['sessions'])} sessions x {len(config.planners)} planners x {len(config.policies)} policies, "
        f"{config.raters} computational raters (proxy): best AVG {best['mean']:.1f} ({best['condition']}) -> {args.out}"
    )
    return 0
