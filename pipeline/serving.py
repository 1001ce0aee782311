"""Running a local HTTP server in the foreground until Ctrl-C (`copolicy serve`, `copolicy ratings serve`)."""

from __future__ import annotations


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
