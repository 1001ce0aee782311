"""`copolicy diagnose`: diagnostics of what the task demands and where policies stand."""

from __future__ import annotations

import argparse

from copolicy.commands import ladder, perception_probe


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy diagnose ladder` and `copolicy diagnose perception`."""
    d = sub.add_parser("diagnose", help="diagnostics of what the task demands and where policies stand")
    dsub = d.add_subparsers(dest="diagnostic", required=True)
    ladder.register(dsub)
    perception_probe.register(dsub)
