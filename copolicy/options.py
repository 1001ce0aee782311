"""Command-line options every stage command shares."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_force_option(parser: argparse.ArgumentParser) -> None:
    """`--force`: replace an --out folder that is not empty and not this command's previous output
    (never one that holds the command's inputs; `infra.outputs`)."""
    parser.add_argument("--force", action="store_true", help="replace a non-empty --out folder that another command or person wrote")


def add_params_options(parser: argparse.ArgumentParser) -> None:
    """`--params FILE` (default: ./params.yaml when present, else the built-in defaults) and
    `--profile NAME` (default: the file's `profile:`), read by `copolicy.params.params_from_args`."""
    parser.add_argument("--params", type=Path, help="params file (default: ./params.yaml if present, else the built-in defaults)")
    parser.add_argument("--profile", help="params profile: smoke, default or paper (default: the params file's `profile`)")


def _number(kind: type, minimum: float, inclusive: bool, what: str, maximum: float = float("inf")):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if (
            value != value
            or value in (float("inf"), float("-inf"))
            or value < minimum
            or (value == minimum and not inclusive)
            or value > maximum
        ):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return value

    parse.__name__ = what  # argparse names the type in its messages
    return parse


# argparse `type=` checks: a bad value exits 2 with "argument --tempo: expected a positive number, got '0'"
positive_number = _number(float, 0.0, False, "a positive number")
non_negative_number = _number(float, 0.0, True, "a number >= 0")
positive_int = _number(int, 1, True, "a whole number >= 1")
non_negative_int = _number(int, 0, True, "a whole number >= 0")
port_number = _number(int, 0, True, "a TCP port in 0-65535 (0: any free port)", maximum=65535)
tempo_bpm = _number(float, 0.0, False, "a tempo in (0, 1000] BPM", maximum=1000.0)
beats_per_bar = _number(float, 0.0, False, "beats per bar in (0, 64]", maximum=64.0)
