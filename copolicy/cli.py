"""`copolicy`: one console script, a subcommand per pipeline stage (the composition root).

Each module of `copolicy.commands` exposes `register(subparsers)`, which adds its parser and
sets `handler`; the packages below (`pipeline`, `training`, `evaluation`) know nothing of it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must be set before mujoco is imported

COMMAND_MODULES = tuple(
    f"copolicy.commands.{name}"
    for name in (
        "collect",
        "dataset",
        "anchors",
        "ratings",
        "publish",
        "music",
        "planner",
        "train",
        "evaluate",
        "openloop",
        "diagnose",
        "live",
        "cocreate",
        "listeners",
        "report",
    )
)


def build_parser() -> argparse.ArgumentParser:
    """The `copolicy` argument parser with every subcommand's module registered."""
    parser = argparse.ArgumentParser(
        prog="copolicy",
        description="Co-policy pipeline: simulated chime world, demonstrations, datasets, policies, evaluation.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run `copolicy ARGV`; returns the exit status (2 with a message naming the file or field for bad input)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:  # ConfigError and CorruptRecordingError are ValueErrors
        print(f"copolicy {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
