"""`copolicy diagnose perception`: did a policy see the target tube (evaluation/perception_probe.py)?"""

from __future__ import annotations

import argparse
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, positive_int


def register(dsub: argparse._SubParsersAction) -> None:
    """Add `perception` to the `diagnose` subcommands (`copolicy.commands.diagnose`)."""
    p = dsub.add_parser(
        "perception",
        help="on a suite's pre-action frames: does the strike aim at the target tube, does a probe of the image feature find it",
        description="For a strike-space checkpoint on a suite (default: generalisation): per trial, the tube its predicted strike "
        "aims at and the one a linear probe of its frozen image feature points to, the probe fitted on training-family layouts "
        "(params.yaml `perception_probe`). Writes perception.json and perception.md into --out.",
    )
    p.add_argument("--checkpoint", type=Path, required=True, help="a `copolicy train` output directory")
    p.add_argument("--policy", help="registry variant of the checkpoint's policy")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--suite", default="generalisation", help="built-in suite name or a suite file (expanded on the fly)")
    source.add_argument("--scenarios", type=Path, help="an expanded scenarios file from `copolicy scenarios`")
    p.add_argument("--trials", type=positive_int, help="only the first N trials")
    p.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    p.add_argument("--out", type=Path, required=True)
    add_params_options(p)
    add_force_option(p)
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run_perception_command)


def run_perception_command(args: argparse.Namespace) -> int:
    """`copolicy diagnose perception`: whether a policy saw the target tube, per suite group, into --out."""
    import torch

    from copolicy.commands.evaluate import scenarios_from_args
    from copolicy.params import params_from_args
    from evaluation.perception_probe import diagnose_perception, perception_table
    from infra.atomic import atomic_open, atomic_write_json
    from infra.outputs import own_output

    torch.set_num_threads(args.threads)
    params = params_from_args(args)
    out = own_output(args.out, "diagnose-perception", inputs=[args.checkpoint], force=args.force)
    _, scenarios = scenarios_from_args(args.suite, args.scenarios, params, args.trials)
    result = diagnose_perception(
        args.checkpoint, scenarios, params.world, params.teleop, params.perception_probe, args.policy, progress=not args.no_progress
    )
    atomic_write_json(out / "perception.json", result)
    table = perception_table(result)
    with atomic_open(out / "perception.md", "w") as handle:
        handle.write(table)
    print(table)
    return 0
