"""The planner as a long-lived local service (`copolicy serve`): load the bank once, answer
plan requests in milliseconds.

`POST /plan` takes a JSON object — `instruction` (str), `seed_notes` (list of pitch names),
optional `seed_durations_beats` (list, default 1 beat each), `occluded` / `vibrating` /
`unreachable` (lists of pitch names), `tempo_bpm` (number) — and answers with the same record
`copolicy plan` prints (`plan_record`) plus `service_ms`, the time spent in the request. `GET
/health` answers `{"ok": true, "planner": ...}`. A malformed request is answered 400 with
`{"error": ...}` naming the field, a body or a seed larger than the service plans for with 413,
and an unexpected failure with 500: every request gets an answer. The work of one request is
bounded (`MAX_SEED_NOTES`, `MAX_INSTRUCTION_CHARS`, `MAX_BODY_BYTES`). The server binds 127.0.0.1
unless told otherwise.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from cocreation.planner.request import PlanRequest
from cocreation.planner.variation import respond

MAX_BODY_BYTES = 64 * 1024
MAX_SEED_NOTES = 64  # a seed motif, not a score: the variation's work grows with it (~2.6 ms a note)
MAX_INSTRUCTION_CHARS = 2000
LIST_FIELDS = ("seed_notes", "occluded", "vibrating", "unreachable")


class TooLarge(ValueError):
    """A request larger than the service plans for (answered 413)."""


def _text(field: str, value: str) -> str:
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"{field}: not valid Unicode text (a lone surrogate)") from None
    return value


def plan_record(parsed, response) -> dict:
    """The JSON record of one planning call (what `copolicy plan` prints)."""
    return {
        "backend": parsed.backend,
        "fallback_reason": parsed.fallback_reason,
        "anchors": list(parsed.anchor_ids),
        "parse_latency_ms": round(parsed.latency_ms, 1),
        "plan": parsed.plan.to_dict(),
        "response": response.to_dict(),
    }


@dataclass
class PlanService:
    """A parser (e.g. `AnchoredParser(bank)`) and the instrument it plans for."""

    parser: Any
    instrument: tuple[str, ...]

    def request_from(self, body: Any) -> PlanRequest:
        """A `PlanRequest` from a decoded JSON body; ValueError names the offending field."""
        if not isinstance(body, dict):
            raise ValueError("request: expected a JSON object")
        unknown = set(body) - {"instruction", "seed_durations_beats", "tempo_bpm", *LIST_FIELDS}
        if unknown:
            raise ValueError(f"request: unknown field(s) {sorted(unknown)}")
        if not isinstance(body.get("instruction"), str) or not body["instruction"].strip():
            raise ValueError("instruction: expected a non-empty string")
        if len(body["instruction"]) > MAX_INSTRUCTION_CHARS:
            raise TooLarge(f"instruction: at most {MAX_INSTRUCTION_CHARS} characters, got {len(body['instruction'])}")
        _text("instruction", body["instruction"])
        for field in LIST_FIELDS:
            value = body.get(field, [])
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ValueError(f'{field}: expected a list of pitch names, e.g. ["C4", "E4"]')
            if len(value) > MAX_SEED_NOTES:
                raise TooLarge(f"{field}: at most {MAX_SEED_NOTES} notes a request, got {len(value)}")
            for v in value:
                _text(field, v)
        seed = tuple(body.get("seed_notes", []))
        durations = body.get("seed_durations_beats", [1.0] * len(seed))
        if (
            not isinstance(durations, list)
            or not all(isinstance(d, (int, float)) and not isinstance(d, bool) and 0 < d <= 64 for d in durations)
            or len(durations) != len(seed)
        ):
            raise ValueError("seed_durations_beats: expected one number in (0, 64] beats per seed note")
        tempo = body.get("tempo_bpm")
        if tempo is not None and (not isinstance(tempo, (int, float)) or not 20 <= tempo <= 300):
            raise ValueError(f"tempo_bpm: expected a number in [20, 300], got {tempo!r}")
        return PlanRequest(
            body["instruction"],
            seed,
            tuple(float(d) for d in durations),
            self.instrument,
            tuple(body.get("occluded", [])),
            tuple(body.get("vibrating", [])),
            tuple(body.get("unreachable", [])),
            None if tempo is None else float(tempo),
        )

    def plan(self, body: Any) -> dict:
        """Plan one HTTP request body: the parsed plan, the response N^r, and the service time (ms)."""
        start = time.perf_counter()
        request = self.request_from(body)
        parsed = self.parser.parse(request)
        record = plan_record(parsed, respond(parsed.plan, request.seed_notes, request.seed_durations_beats))
        return {**record, "service_ms": round((time.perf_counter() - start) * 1e3, 2)}


def make_server(service: PlanService, host: str = "127.0.0.1", port: int = 8765) -> ThreadingHTTPServer:
    """An HTTP server for `service` (not yet serving: call `serve_forever`); port 0 picks a free one."""

    class Handler(BaseHTTPRequestHandler):
        def _reply(self, status: int, payload: dict) -> None:
            data = json.dumps(payload).encode()
            self.send_response(status)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def do_GET(self) -> None:  # noqa: N802 (http.server's names)
            if self.path == "/health":
                self._reply(200, {"ok": True, "planner": getattr(service.parser, "name", type(service.parser).__name__)})
            else:
                self._reply(404, {"error": f"no route GET {self.path}; use POST /plan or GET /health"})

        def do_POST(self) -> None:  # noqa: N802
            if self.path != "/plan":
                self._reply(404, {"error": f"no route POST {self.path}; use POST /plan"})
                return
            raw = self.headers.get("Content-Length") or "0"
            if not raw.isdigit():
                self._reply(400, {"error": f"Content-Length: expected a whole number of bytes, got {raw!r}"})
                return
            length = int(raw)
            if length > MAX_BODY_BYTES:
                self.close_connection = True  # the body is not read
                self._reply(413, {"error": f"request: at most {MAX_BODY_BYTES} bytes, got {length}"})
                return
            if length == 0:
                self._reply(400, {"error": f"request: expected a JSON body of 1..{MAX_BODY_BYTES} bytes"})
                return
            try:
                body = json.loads(self.rfile.read(length))
                self._reply(200, service.plan(body))
            except json.JSONDecodeError as exc:
                self._reply(400, {"error": f"request: not valid JSON ({exc})"})
            except RecursionError:
                self._reply(400, {"error": "request: JSON nested too deeply"})
            except TooLarge as exc:
                self._reply(413, {"error": str(exc)})
            except ValueError as exc:
                self._reply(400, {"error": str(exc)})
            except Exception as exc:  # noqa: BLE001 - every request gets an answer; the console gets the cause
                print(f"serve: POST /plan failed: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
                self._reply(500, {"error": "the planner failed on this request"})

        def log_message(self, format: str, *args) -> None:  # one line per request would drown the console
            pass

    return ThreadingHTTPServer((host, port), Handler)
