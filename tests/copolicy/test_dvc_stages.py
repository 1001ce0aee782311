"""dvc.yaml stays in step with the code: every stage's command parses and every source it depends on exists."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest

from copolicy.cli import build_parser
from copolicy.stage_deps import dvc_stages

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def stages():
    return [(stage.address, stage.cmd, list(stage.deps), list(stage.outs)) for stage in dvc_stages()]


def test_every_stage_command_is_a_copolicy_command_that_parses(stages):
    parser = build_parser()
    for name, cmd, _, _ in stages:
        argv = shlex.split(cmd)
        assert argv[0] == "copolicy", f"{name}: {cmd!r} does not call the one console script"
        try:
            parser.parse_args(argv[1:])
        except SystemExit as exc:
            pytest.fail(f"{name}: `{cmd}` does not parse (exit {exc.code})")


def test_every_dependency_is_produced_by_a_stage_or_exists_in_the_tree(stages):
    produced = {Path(out) for _, _, _, outs in stages for out in outs}
    missing = []
    for name, _, deps, _ in stages:
        for dep in deps:
            path = Path(dep)
            if any(path == out or out in path.parents or path in out.parents for out in produced):  # a folder of outputs counts
                continue
            if not (ROOT / path).exists():
                missing.append(f"{name}: {dep}")
    assert not missing, "dvc.yaml names dependencies that neither exist nor are produced:\n" + "\n".join(missing)
