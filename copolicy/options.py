"""Command-line options every stage command shares."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_params_options(parser: argparse.ArgumentParser) -> None:
    """`--params FILE` (default: ./params.yaml when present, else the built-in defaults) and
    `--profile NAME` (default: the file's `profile:`), read by `copolicy.params.params_from_args`."""
    parser.add_argument("--params", type=Path, help="params file (default: ./params.yaml if present, else the built-in defaults)")
    parser.add_argument("--profile", help="params profile: smoke, default or paper (default: the params file's `profile`)")
