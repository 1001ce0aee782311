"""Warm starts: `copolicy` commands forked from one process that has imported the heavy packages.

`python -m copolicy.warm_start [--preload MODULE ...] -- COMMAND ...` runs COMMAND (e.g. `dvc
repro`) with a `copolicy` of its own first on the PATH. That `copolicy` hands its command line,
working directory, environment and standard streams to a server that imported torch, torchvision,
LeRobot (with transformers, diffusers and Hugging Face datasets) and librosa (whose numba kernels
load at import) once; the server forks, and the fork runs the `copolicy` console script as a fresh
process would. A `copolicy` stage otherwise spends ~10 s importing those packages and ~2 s tearing them
down (2-core AMD EPYC, AVX2), and the smoke pipeline has 53 stages: start-ups were about half of
its 17 min (docs/speed.md, "CI").

What a forked command shares with the server is only what the server did before forking: it
imports the third-party modules of `PRELOAD` and of this project only this module (and the empty
`copolicy/__init__.py`), so every project module is imported after the fork from the files on disk (an edit between two stages is seen, as DVC
sees it). Each fork gets the caller's environment, working directory, `sys.argv`, `sys.path` and
standard streams (passed as file descriptors), the variables the preloaded packages set in the
environment when imported (as a new interpreter's imports would set them), fresh seeds for the unseeded global generators (as
a new interpreter has), default signal handlers, and exits with its command's status; the caller
exits with that status (or the same signal), forwards SIGINT, SIGTERM, SIGHUP and SIGQUIT to it,
and its disappearance terminates the fork. The server refuses a caller whose interpreter prefix or
import-time environment (`IMPORT_TIME_ENV`: what the preloaded packages read when imported)
differs from its own; a refused caller, or one that finds no server, runs the real `copolicy`
itself (`os.execv`), so the command's result never depends on the server being there.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import dataclasses
import io
import json
import os
import random
import runpy
import selectors
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

SOCKET_ENV = "COPOLICY_WARM_SOCKET"  # the server's Unix socket, set for COMMAND by the wrapper
FALLBACK_ENV = "COPOLICY_WARM_FALLBACK"  # the real `copolicy` console script, run when no server answers
PRELOAD = (
    "torch",
    "torchvision",
    "lerobot.policies.pretrained",
    "lerobot.processor",
    "lerobot.datasets.lerobot_dataset",
    "librosa.onset",
    "librosa.core.pitch",
    "pyarrow.parquet",
    "cv2",
)
IMPORT_TIME_ENV = (  # prefixes of the environment variables a preloaded package may read when imported
    "HF_",
    "HUGGINGFACE",
    "TRANSFORMERS",
    "DIFFUSERS",
    "TOKENIZERS",
    "TORCH",
    "PYTORCH",
    "OMP_",
    "MKL_",
    "KMP_",
    "OPENBLAS",
    "NUMBA_",
    "CUDA",
    "LD_",
    "PYTHON",
    "XDG_",
    "ARROW",
    "HOME",
    "TMPDIR",
)
FORWARDED_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)
REAP_INTERVAL_S = 0.05  # how often the server collects the exit status of finished forks
READY_TIMEOUT_S = 300.0  # the wrapper waits this long for the server to finish its imports
HEADER = struct.Struct("!I")  # length prefix of every JSON message


@dataclasses.dataclass(frozen=True)
class Request:
    """What a caller sends: its command line, where and how it runs."""

    argv: list[str]  # `sys.argv` of the command, argv[0] the real console script
    cwd: str
    env: dict[str, str]
    sys_path: list[str]  # `sys.path` a fresh `copolicy` process would have
    prefix: str  # `sys.prefix`: the virtual environment

    def refusal(self, server_env: dict[str, str]) -> str | None:
        """Why a server with environment `server_env` cannot run this request as a fresh process would, or None."""
        if self.prefix != sys.prefix:
            return f"interpreter prefix {self.prefix} is not the server's {sys.prefix}"
        for key in sorted(set(self.env) | set(server_env)):
            if key.startswith(IMPORT_TIME_ENV) and self.env.get(key) != server_env.get(key):
                return f"{key} differs from the server's (read when the preloaded packages were imported)"
        return None


def _send(conn: socket.socket, message: dict, fds: Sequence[int] = ()) -> None:
    data = json.dumps(message).encode()
    payload = HEADER.pack(len(data)) + data
    if fds:
        sent = socket.send_fds(conn, [payload], list(fds))
        conn.sendall(payload[sent:])
    else:
        conn.sendall(payload)


def _receive(conn: socket.socket, max_fds: int = 0) -> tuple[dict | None, list[int]]:
    """One JSON message (None at end of stream) and the file descriptors that came with it."""
    if max_fds:
        data, fds, _, _ = socket.recv_fds(conn, 1 << 16, max_fds)
    else:
        data, fds = conn.recv(1 << 16), []
    if not data:
        return None, fds
    while len(data) < HEADER.size:
        data += conn.recv(HEADER.size - len(data))
    (length,) = HEADER.unpack(data[: HEADER.size])
    while len(data) < HEADER.size + length:
        chunk = conn.recv(HEADER.size + length - len(data))
        if not chunk:
            return None, fds
        data += chunk
    return json.loads(data[HEADER.size : HEADER.size + length]), fds


# --- the fork ---------------------------------------------------------------------------------


def _text_stream(fd: int, mode: str, unbuffered: bool) -> io.TextIOWrapper:
    """A standard stream on `fd` buffered as a new interpreter buffers it (line-buffered on a terminal, stderr always)."""
    if mode == "r":
        return open(fd, closefd=False)  # noqa: SIM115 - the process's stdin for as long as it lives
    stream = open(fd, "w", closefd=False, errors="backslashreplace" if fd == 2 else "strict")  # noqa: SIM115 - likewise
    stream.reconfigure(line_buffering=fd == 2 or unbuffered or os.isatty(fd), write_through=unbuffered)
    return stream


def _run_forked(request: Request, fds: list[int], signal_mask: set) -> NoReturn:
    """The fork: become the caller's `copolicy` process, run its console script as `__main__`, exit
    with its status. `signal_mask`: the mask to restore once the default handlers are in place."""
    code = 1
    try:
        for sig in FORWARDED_SIGNALS:
            signal.signal(sig, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, signal_mask)  # a signal that came meanwhile is delivered now
        for target, fd in enumerate(fds):
            if fd != target:
                os.dup2(fd, target)
                os.close(fd)
        os.chdir(request.cwd)
        os.environ.clear()
        os.environ.update(request.env)
        sys.argv = list(request.argv)
        sys.path[:] = request.sys_path
        unbuffered = bool(request.env.get("PYTHONUNBUFFERED"))
        sys.stdin = sys.__stdin__ = _text_stream(0, "r", False)
        sys.stdout = sys.__stdout__ = _text_stream(1, "w", unbuffered)
        sys.stderr = sys.__stderr__ = _text_stream(2, "w", unbuffered)
        random.seed()
        _reseed_numpy()
        try:
            runpy.run_path(request.argv[0], run_name="__main__")
            code = 0
        except SystemExit as exc:
            code = _exit_code(exc.code)
        except KeyboardInterrupt:
            traceback.print_exc()
            code = 128 + signal.SIGINT
        except BaseException:  # noqa: BLE001 - printed as an uncaught exception is, exit status 1
            traceback.print_exc()
            code = 1
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):  # a closed pipe: nothing more can be said
                stream.flush()
        os._exit(code)


def _exit_code(value: object) -> int:
    """The status `sys.exit(value)` gives a process (None 0, an int itself, anything else printed and 1)."""
    if value is None:
        return 0
    if isinstance(value, int):
        return value & 0xFF
    print(value, file=sys.stderr)
    return 1


def _reseed_numpy() -> None:
    """numpy's legacy global generator is seeded from the OS when numpy is imported: give the fork its own."""
    numpy = sys.modules.get("numpy")
    if numpy is not None:
        numpy.random.seed(int.from_bytes(os.urandom(4), "little"))


# --- the server -------------------------------------------------------------------------------


class Server:
    """Accepts callers on `listener` and forks one process per command (single-threaded, so forks are safe)."""

    def __init__(self, listener: socket.socket, env_before_imports: dict[str, str], log=sys.stderr) -> None:
        self.listener = listener
        self.log = log
        self.env = env_before_imports  # what the preloaded packages saw when imported
        self.set_by_imports = {k: v for k, v in os.environ.items() if env_before_imports.get(k) != v}
        self.selector = selectors.DefaultSelector()
        self.selector.register(listener, selectors.EVENT_READ)
        self.callers: dict[int, socket.socket] = {}  # fork pid -> its caller's connection
        self.stopping = False

    def serve(self) -> None:
        """Accept callers and reap finished forks until SIGTERM or SIGINT."""
        signal.signal(signal.SIGTERM, lambda *_: setattr(self, "stopping", True))
        signal.signal(signal.SIGINT, lambda *_: setattr(self, "stopping", True))
        while not self.stopping:
            for key, _ in self.selector.select(timeout=REAP_INTERVAL_S):
                if key.fileobj is self.listener:
                    self._accept()
                else:
                    self._caller_event(key.fileobj, key.data)
            self._reap()
        for pid in list(self.callers):
            os.kill(pid, signal.SIGTERM)
        while self.callers:
            self._reap(block=True)

    def _accept(self) -> None:
        conn, _ = self.listener.accept()
        conn.settimeout(10.0)
        try:
            message, fds = _receive(conn, max_fds=3)
            if message is None or len(fds) != 3:
                raise ValueError("expected a request with three file descriptors")
            request = Request(**message)
        except (OSError, ValueError, TypeError) as exc:
            print(f"warm start: dropped a malformed request ({exc})", file=self.log, flush=True)
            conn.close()
            return
        refusal = request.refusal(self.env)
        if refusal:
            print(f"warm start: refused {' '.join(request.argv[1:3])}: {refusal}", file=self.log, flush=True)
            _send(conn, {"refused": refusal})
            for fd in fds:
                os.close(fd)
            conn.close()
            return
        for stream in (sys.stdout, sys.stderr, self.log):
            stream.flush()
        # held until the fork has its default handlers: a signal in between would reach the server's
        # own handler in the fork (which only sets a flag) and be lost
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, FORWARDED_SIGNALS)
        pid = os.fork()
        if pid == 0:
            self.selector.close()
            self.listener.close()
            for other in self.callers.values():
                other.close()
            conn.close()
            _run_forked(dataclasses.replace(request, env={**request.env, **self.set_by_imports}), fds, blocked)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        for fd in fds:
            os.close(fd)
        print(f"warm start: pid {pid}: copolicy {' '.join(request.argv[1:])}", file=self.log, flush=True)
        _send(conn, {"pid": pid})
        self.callers[pid] = conn
        self.selector.register(conn, selectors.EVENT_READ, pid)

    def _caller_event(self, conn: socket.socket, pid: int) -> None:
        """A caller's connection is readable: it only ever closes, and then its command is terminated."""
        try:
            data = conn.recv(1)
        except OSError:
            data = b""
        if not data:
            self.selector.unregister(conn)
            os.kill(pid, signal.SIGTERM)

    def _reap(self, block: bool = False) -> None:
        while self.callers:
            try:
                pid, status = os.waitpid(-1, 0 if block else os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
            conn = self.callers.pop(pid, None)
            if conn is None:
                continue
            with contextlib.suppress(OSError):  # the caller has gone
                _send(conn, {"status": os.waitstatus_to_exitcode(status)})
            with contextlib.suppress(KeyError):  # unregistered when its caller went
                self.selector.unregister(conn)
            conn.close()
            if block:
                return


def serve(socket_path: Path, preload: Sequence[str]) -> None:
    """Import `preload`, then serve callers on a Unix socket at `socket_path` until SIGTERM."""
    import importlib

    started, env_before_imports = time.monotonic(), dict(os.environ)
    for name in preload:
        importlib.import_module(name)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    partial = socket_path.with_name(socket_path.name + ".binding")
    listener.bind(str(partial))
    listener.listen(16)
    os.replace(partial, socket_path)  # the socket appears only once it accepts
    print(
        f"warm start: {len(preload)} packages imported in {time.monotonic() - started:.1f} s; serving {socket_path}",
        file=sys.stderr,
        flush=True,
    )
    Server(listener, env_before_imports).serve()


# --- the caller -------------------------------------------------------------------------------


def call(argv: Sequence[str]) -> NoReturn:
    """Run `copolicy ARGV` through the server of `$COPOLICY_WARM_SOCKET`, or as the real console script."""
    fallback = os.environ.get(FALLBACK_ENV, "")
    if not fallback:
        print(f"copolicy (warm start): {FALLBACK_ENV} is not set: expected the path of the real `copolicy`", file=sys.stderr)
        sys.exit(2)
    request = Request([fallback, *argv], os.getcwd(), dict(os.environ), [str(Path(fallback).parent), *sys.path[1:]], sys.prefix)
    accepted = _connect(os.environ.get(SOCKET_ENV, ""), request)
    if accepted is None:
        os.execv(fallback, [fallback, *argv])
    conn, pid = accepted
    for sig in FORWARDED_SIGNALS:
        signal.signal(sig, lambda number, _frame: os.kill(pid, number))
    reply, _ = _receive(conn)
    if reply is None:
        print(f"copolicy (warm start): the server went away while pid {pid} ran", file=sys.stderr)
        sys.exit(1)
    status = int(reply["status"])
    if status < 0:
        signal.signal(-status, signal.SIG_DFL)
        os.kill(os.getpid(), -status)
    sys.exit(status)


def _connect(socket_path: str, request: Request) -> tuple[socket.socket, int] | None:
    """(the connection, the fork's pid) where a server at `socket_path` accepted `request`, else None."""
    if not socket_path:
        return None
    conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        conn.connect(socket_path)
        _send(conn, request.__dict__, fds=(0, 1, 2))
        reply, _ = _receive(conn)
    except OSError:
        reply = None
    if reply is None or "pid" not in reply:
        conn.close()
        return None
    return conn, int(reply["pid"])


# --- the wrapper ------------------------------------------------------------------------------


def run(command: Sequence[str], preload: Sequence[str] = PRELOAD) -> int:
    """Run `command` with a warm-start `copolicy` first on its PATH; its exit status."""
    real = shutil.which("copolicy")
    if real is None:
        print("python -m copolicy.warm_start: `copolicy` is not on the PATH (run `make setup`)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="copolicy-warm-") as scratch:
        socket_path, shim = Path(scratch) / "server.sock", Path(scratch) / "bin" / "copolicy"
        shim.parent.mkdir()
        shim.write_text(f'#!/bin/sh\nexec {sys.executable} -m copolicy.warm_start call "$@"\n')
        shim.chmod(0o755)
        args = [sys.executable, "-m", "copolicy.warm_start", "serve", str(socket_path), *(f"--preload={m}" for m in preload)]
        server = subprocess.Popen(args)
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not socket_path.exists() and server.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        if not socket_path.exists():
            print("python -m copolicy.warm_start: the server did not start; every `copolicy` starts cold", file=sys.stderr)
        env = dict(
            os.environ, PATH=f"{shim.parent}{os.pathsep}{os.environ.get('PATH', '')}", **{SOCKET_ENV: str(socket_path), FALLBACK_ENV: real}
        )
        try:
            return subprocess.call(list(command), env=env)
        finally:
            server.terminate()
            server.wait(timeout=60)


def main(argv: list[str] | None = None) -> int:
    """`python -m copolicy.warm_start -- COMMAND...`: run COMMAND with `copolicy` forked from a warm server."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["call"]:
        call(argv[1:])
    if argv[:1] == ["serve"]:
        parser = argparse.ArgumentParser(prog="python -m copolicy.warm_start serve")
        parser.add_argument("socket", type=Path)
        parser.add_argument("--preload", action="append", default=[])
        args = parser.parse_args(argv[1:])
        serve(args.socket, args.preload)
        return 0
    parser = argparse.ArgumentParser(prog="python -m copolicy.warm_start", description=__doc__.split("\n\n")[0])
    parser.add_argument("--preload", action="append", help=f"a module the server imports (repeatable; default: {', '.join(PRELOAD)})")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- COMMAND ...: what to run, e.g. -- dvc repro")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("expected a command after --, e.g. -- dvc repro")
    return run(command, tuple(args.preload) if args.preload else PRELOAD)


if __name__ == "__main__":
    sys.exit(main())
