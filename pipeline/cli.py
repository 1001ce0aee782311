"""`copolicy`: one console script, a subcommand per pipeline stage.

Each stage module exposes `register(subparsers)`, which adds its parser and sets `handler`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering; must be set before mujoco is imported

COMMAND_MODULES = ("pipeline.record.collect_command", "pipeline.dataset.commands", "pipeline.anchors.commands", "pipeline.ratings.commands", "pipeline.publish_command", "pipeline.music.commands", "pipeline.planner.commands", "training.commands", "evaluation.commands", "evaluation.openloop", "evaluation.ladder_command", "evaluation.live_command", "evaluation.cocreate.commands", "evaluation.cocreate.score_command", "evaluation.reporting.commands")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="copolicy",
        description="Co-policy pipeline: simulated chime world, demonstrations, datasets, policies, evaluation.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:  # ConfigError and CorruptRecordingError are ValueErrors
        print(f"copolicy {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
