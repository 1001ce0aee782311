"""`copolicy.warm_start`: commands forked from a warm server behave as fresh processes, or run cold."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from copolicy.warm_start import FALLBACK_ENV, SOCKET_ENV

ROOT = Path(__file__).resolve().parents[2]
COPOLICY = Path(sys.executable).parent / "copolicy"  # the real console script of this environment

# A stand-in console script: what a fork runs is the caller's argv[0], so the server's side of every
# case (streams, status, signals, environment) is exercised without the pipeline's imports.
PROBE = """import json, os, sys, time
import numpy
print(json.dumps({"pid": os.getpid(), "argv": sys.argv, "cwd": os.getcwd(), "marker": os.environ.get("WARM_TEST_MARKER"),
                  "draw": int(numpy.random.randint(1 << 30)), "main": __name__}), flush=True)
print("to stderr", file=sys.stderr, flush=True)
mode = sys.argv[1]
if mode == "sleep":
    time.sleep(60)
if mode == "fail":
    raise RuntimeError("boom")
sys.exit(int(mode))
"""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A warm server preloading numpy; yields (socket path, its log file); stopped afterwards."""
    scratch = tmp_path_factory.mktemp("warm")
    socket_path, log = scratch / "server.sock", scratch / "server.log"
    with open(log, "w") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "copolicy.warm_start", "serve", str(socket_path), "--preload=numpy"], stderr=out, cwd=ROOT
        )
    deadline = time.monotonic() + 60
    while not socket_path.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert socket_path.exists(), log.read_text()
    yield socket_path, log
    proc.terminate()
    assert proc.wait(timeout=30) == 0


def _caller(tmp_path: Path, socket_path: Path | str, *args: str, **env: str) -> subprocess.Popen:
    probe = tmp_path / "probe"
    probe.write_text(f"#!{sys.executable}\n{PROBE}")
    probe.chmod(0o755)
    environ = dict(os.environ, **{SOCKET_ENV: str(socket_path), FALLBACK_ENV: str(probe)}, **env)
    return subprocess.Popen(
        [sys.executable, "-m", "copolicy.warm_start", "call", *args],
        cwd=tmp_path,
        env=environ,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finish(proc: subprocess.Popen) -> tuple[int, dict, str]:
    out, err = proc.communicate(timeout=60)
    return proc.returncode, json.loads(out.splitlines()[0]), err


def test_a_fork_has_the_callers_streams_cwd_argv_environment_and_status(server, tmp_path):
    socket_path, log = server
    runs = [_finish(_caller(tmp_path, socket_path, code, WARM_TEST_MARKER=f"m{code}")) for code in ("0", "7")]
    for (rc, seen, err), code in zip(runs, (0, 7)):
        assert rc == code and "to stderr" in err
        assert seen["cwd"] == str(tmp_path) and seen["argv"][1:] == [str(code)] and seen["marker"] == f"m{code}"
        assert seen["main"] == "__main__"
    forks = [seen["pid"] for _, seen, _ in runs]
    assert all(f"pid {pid}: copolicy" in log.read_text() for pid in forks)  # both ran as forks of the server
    assert runs[0][1]["draw"] != runs[1][1]["draw"]  # unseeded global generators are reseeded per fork, as per process


def test_an_uncaught_exception_prints_its_traceback_and_exits_1(server, tmp_path):
    rc, _, err = _finish(_caller(tmp_path, server[0], "fail"))
    assert rc == 1 and "RuntimeError: boom" in err and "Traceback" in err


def test_a_signal_to_the_caller_reaches_its_fork_and_a_vanished_caller_ends_it(server, tmp_path):
    for how in (signal.SIGTERM, signal.SIGKILL):
        proc = _caller(tmp_path, server[0], "sleep")
        fork = json.loads(proc.stdout.readline())["pid"]
        os.kill(proc.pid, how)
        assert proc.wait(timeout=30) == -how
        deadline = time.monotonic() + 10  # SIGTERM is forwarded; after SIGKILL the server sees the caller gone
        while _alive(fork) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(fork), f"fork {fork} outlived its caller ({how.name})"
        proc.stdout.close()
        proc.stderr.close()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def test_a_caller_the_server_cannot_serve_runs_the_real_script_itself(server, tmp_path):
    socket_path, log = server
    refused = _caller(tmp_path, socket_path, "3", HF_HUB_OFFLINE="0" if os.environ.get("HF_HUB_OFFLINE") == "1" else "1")
    rc, seen, _ = _finish(refused)
    assert rc == 3 and seen["pid"] == refused.pid  # exec'd in place: no fork
    assert "refused 3: HF_HUB_OFFLINE differs" in log.read_text()
    no_server = _caller(tmp_path, tmp_path / "absent.sock", "4")
    rc, seen, _ = _finish(no_server)
    assert rc == 4 and seen["pid"] == no_server.pid


def test_the_wrapper_runs_real_copolicy_commands_warm_with_the_outputs_of_cold_ones(tmp_path):
    """`python -m copolicy.warm_start -- CMD`: the same scenarios file as a cold `copolicy scenarios`,
    the bad-input exit status 2 and its message, every `copolicy` a fork of the server."""
    env = dict(os.environ, PATH=f"{COPOLICY.parent}{os.pathsep}{os.environ['PATH']}")
    scenarios = ["scenarios", "--params", str(ROOT / "params.yaml"), "--profile", "smoke", "--suite", "ablation"]
    subprocess.run([str(COPOLICY), *scenarios, "--out", str(tmp_path / "cold.json")], check=True, env=env, capture_output=True)
    script = (
        f"copolicy {' '.join(scenarios)} --out warm.json && "
        "copolicy train --params missing.yaml --policy gmp --seed 0 --dataset d --perception p --out o; echo $? > bad.rc"
    )
    done = subprocess.run(
        [sys.executable, "-m", "copolicy.warm_start", "--preload=numpy", "--", "sh", "-c", script],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "warm.json").read_bytes() == (tmp_path / "cold.json").read_bytes()
    assert (tmp_path / "bad.rc").read_text().strip() == "2" and "missing.yaml" in done.stderr
    assert done.stderr.count(": copolicy ") == 2  # both commands forked


def test_the_wrapper_needs_a_command():
    done = subprocess.run([sys.executable, "-m", "copolicy.warm_start"], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 2 and "expected a command" in done.stderr
