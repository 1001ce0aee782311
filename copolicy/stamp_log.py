"""Prefix every line of stdin with its UTC arrival time (`2026-12-20T01:02:03Z <line>`), flushed per
line: `make repro` pipes `dvc repro` through it into the run's log, which
`copolicy.publish_report` reads stage times from."""

from __future__ import annotations

import sys
from datetime import UTC, datetime


def stamp(lines, out) -> None:
    for line in lines:
        out.write(f"{datetime.now(UTC).strftime('%Y-%m-%dT%H:%M:%SZ')} {line}")
        out.flush()


if __name__ == "__main__":
    stamp(sys.stdin, sys.stdout)
