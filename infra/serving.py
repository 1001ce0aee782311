"""Running a local HTTP server in the foreground until Ctrl-C (`copolicy serve`, `copolicy ratings serve`)."""

from __future__ import annotations

import socket
from collections.abc import Callable


def _cannot_listen(host: str, port: int, exc: OSError) -> RuntimeError:
    return RuntimeError(f"--host {host} --port {port}: cannot listen there ({exc.strerror or exc})")


def listening(make_server: Callable[[], object], host: str, port: int):
    """`make_server()`, or RuntimeError naming the address when the socket cannot be bound (in use,
    not an address of this machine, a privileged port)."""
    try:
        return make_server()
    except OSError as exc:
        raise _cannot_listen(host, port, exc) from None


def bound_socket(host: str, port: int) -> socket.socket:
    """A listening TCP socket on (host, port), or RuntimeError naming the address (for servers that
    would otherwise print and exit on a bind error, such as werkzeug's)."""
    try:
        return socket.create_server((host, port))
    except OSError as exc:
        raise _cannot_listen(host, port, exc) from None


def serve_until_interrupted(server, banner: str) -> int:
    """Print `banner` (with the bound address appended), serve until KeyboardInterrupt, close."""
    host, port = server.server_address[:2]
    print(f"{banner} on http://{host}:{port}/ ; Ctrl-C stops", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0
