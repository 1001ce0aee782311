"""`copolicy diagnose ladder`: the learnability ladder (evaluation/ladder.py)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, positive_int


def register(dsub: argparse._SubParsersAction) -> None:
    """Add `ladder` to the `diagnose` subcommands (`copolicy.commands.diagnose`)."""
    lad = dsub.add_parser(
        "ladder",
        help="expert under perception/action errors, blind expert, policies, demonstration consistency",
        description="Closed-loop rungs on the validation suite (params.yaml `ladder`): the expert, the expert planning for a "
        "mis-located rack, with constant joint offsets, blind (nominal rack pose), and the given checkpoints; plus the "
        "spread of the demonstrations' joint waypoints for near-identical scenes. Writes ladder.json and ladder.md.",
    )
    lad.add_argument("--out", type=Path, default=Path("runs/ladder"))
    lad.add_argument(
        "--checkpoint",
        action="append",
        default=[],
        metavar="NAME=DIR[:VARIANT]",
        help="a policy rung besides params ladder.policies: a `copolicy train` output, optionally a registry variant (repeatable)",
    )
    lad.add_argument("--trials", type=positive_int, help="first N trials of the suite (default: ladder.trials)")
    lad.add_argument("--workers", type=positive_int)
    add_params_options(lad)
    add_force_option(lad)
    lad.add_argument("--no-progress", action="store_true")
    lad.set_defaults(handler=run_ladder_command)


def _policy_rungs(items: list[str]):
    from evaluation.ladder import PolicyRung

    rungs = []
    for item in items:
        name, sep, rest = item.partition("=")
        if not sep or not name or not rest:
            raise ValueError(f"--checkpoint {item!r}: expected NAME=DIR or NAME=DIR:VARIANT")
        directory, _, variant = rest.partition(":")
        rungs.append(PolicyRung(name, directory, variant or None))
    return tuple(rungs)


def run_ladder_command(args: argparse.Namespace) -> int:
    """`copolicy diagnose ladder`: the learnability ladder into --out, its table printed."""
    from copolicy.params import params_from_args
    from evaluation.ladder import run_ladder

    params = params_from_args(args)
    config = params.ladder if args.trials is None else dataclasses.replace(params.ladder, trials=args.trials)
    evaluate_config = params.evaluate if args.workers is None else dataclasses.replace(params.evaluate, workers=args.workers)
    rungs = _policy_rungs([f"{name}={directory}" for name, directory in config.policies.items()] + args.checkpoint)
    result = run_ladder(
        args.out,
        params.world,
        params.teleop,
        dataclasses.replace(evaluate_config, save_audio=False),
        config,
        rungs,
        progress=not args.no_progress,
    )
    worst = min(result["rungs"], key=lambda r: r["acc_a"]["mean"])
    c = result["consistency"]
    print(
        f"ladder: {len(result['rungs'])} rungs x {result['trials']} trials on {result['suite']}; lowest {worst['rung']} "
        f"Acc_a {worst['acc_a']['mean']:.2f}; demo waypoint spread median {c['median_rad']:.4f} rad -> {args.out}/ladder.md"
    )
    return 0
