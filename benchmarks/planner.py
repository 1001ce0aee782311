"""Planner latency per parse backend (median and p90 over repeated calls, warm, 1 torch thread)
plus f_plan latency, and three example plans.

Backends measured: anchored and unanchored (MiniLM, CPU), transformers on a tiny random
Qwen2-VL (a code-path timing, not a real model: real weights are not available offline), and
openai against a local stub server answering with a fixed valid plan (HTTP round trip only).
Then the interactive paths: a cold `copolicy plan` (a fresh process: imports, bank, embedder)
and a warm `copolicy serve` request (POST /plan over local HTTP, the bank loaded once).
Run: `.venv/bin/python benchmarks/planner.py [--bank datasets/anchors] [--calls 20]`.
"""

from __future__ import annotations

import argparse
import http.server
import json
import logging
import os
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import torch

from cocreation.anchors.bank import AnchorBank
from cocreation.planner.parsers import AnchoredParser, OpenAIParser, TransformersParser, UnanchoredParser
from cocreation.planner.request import PlanRequest
from cocreation.planner.tiny_qwen2vl import make_tiny_qwen2vl
from cocreation.planner.variation import respond
from pipeline.sim.config import DIATONIC7

EXAMPLES = (
    PlanRequest("make it joyful", ("C4", "E4", "G4"), (1.0, 1.0, 2.0), DIATONIC7, occluded=("F4",)),
    PlanRequest("a sad, slow answer", ("A4", "G4", "E4", "D4"), (1.0, 1.0, 1.0, 1.0), DIATONIC7, vibrating=("B4",)),
    PlanRequest(
        "something playful and bouncy", ("G4", "E4", "G4", "A4", "G4"), (0.5, 0.5, 0.5, 0.5, 1.0), DIATONIC7, occluded=("C4", "D4")
    ),
)


def timed(fn, calls: int) -> tuple[float, float]:
    fn()  # warm
    samples = []
    for _ in range(calls):
        start = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - start) * 1e3)
    return float(np.median(samples)), float(np.percentile(samples, 90))


class _Stub(http.server.BaseHTTPRequestHandler):
    def do_POST(self):  # noqa: N802
        self.rfile.read(int(self.headers["Content-Length"]))
        plan = {
            "intent": "create",
            "style": "joyful",
            "tempo_bpm": 120,
            "meter": "4/4",
            "key": "C major",
            "human_seed": ["C4", "E4", "G4"],
            "robot_role": "accompaniment",
            "available_notes": ["C4", "D4", "E4", "G4", "A4", "B4"],
            "max_latency_ms": 500,
            "hand_assignment": "alternate",
            "dynamics": "mf",
        }
        body = json.dumps({"choices": [{"message": {"content": json.dumps(plan)}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def time_parsers(bank: AnchorBank, anchored: AnchoredParser, request, calls: int) -> None:
    """Warm `parse` latency of each backend (the anchored and unanchored parsers, a tiny random
    Qwen2-VL through transformers, an OpenAI-style endpoint on a local stub) and of `f_plan`."""
    server = http.server.HTTPServer(("127.0.0.1", 0), _Stub)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    with tempfile.TemporaryDirectory() as tmp:
        backends = {
            "anchored": anchored,
            "unanchored": UnanchoredParser(),
            "transformers (tiny random Qwen2-VL, 64 new tokens)": TransformersParser(
                make_tiny_qwen2vl(Path(tmp) / "q"), fallback=anchored, bank=bank, max_new_tokens=64
            ),
            "openai (local stub server)": OpenAIParser(f"http://127.0.0.1:{server.server_port}/v1", "stub", fallback=anchored, bank=bank),
        }
        for name, backend in backends.items():
            med, p90 = timed(lambda backend=backend: backend.parse(request), calls)
            print(f"parse[{name}]: median {med:.1f} ms, p90 {p90:.1f} ms ({calls} warm calls, 1 thread)")
    plan = anchored.parse(request).plan
    med, p90 = timed(lambda: respond(plan, request.seed_notes, request.seed_durations_beats), calls)
    print(f"f_plan: median {med:.1f} ms, p90 {p90:.1f} ms")
    server.shutdown()


def time_cold_cli(bank_path: Path, request, runs: int = 3) -> None:
    """`copolicy plan` in a fresh process, start-up included (s)."""
    argv = [sys.executable, "-m", "copolicy.cli", "plan", "--instruction", request.instruction]
    argv += ["--seed-notes", ",".join(request.seed_notes), "--bank", str(bank_path)]
    cold = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        cold.append(time.perf_counter() - start)
    print(f"cold `copolicy plan` (fresh process): median {np.median(cold):.2f} s over {runs} runs")


def time_service(anchored: AnchoredParser, request, calls: int) -> None:
    """`POST /plan` round trips to `copolicy serve`'s plan service on a local port (ms)."""
    from cocreation.planner.service import PlanService, make_server

    service = make_server(PlanService(anchored, request.instrument), port=0)
    threading.Thread(target=service.serve_forever, daemon=True).start()
    body = json.dumps(
        {
            "instruction": request.instruction,
            "seed_notes": list(request.seed_notes),
            "seed_durations_beats": list(request.seed_durations_beats),
            "occluded": list(request.occluded),
        }
    ).encode()

    def post() -> None:
        req = urllib.request.Request(
            f"http://127.0.0.1:{service.server_address[1]}/plan", data=body, headers={"Content-Type": "application/json"}
        )
        with urllib.request.urlopen(req, timeout=10) as reply:
            reply.read()

    med, p90 = timed(post, calls)
    print(f"serve: POST /plan median {med:.1f} ms, p90 {p90:.1f} ms ({calls} warm requests, HTTP round trip included)")
    service.shutdown()


def print_examples(anchored: AnchoredParser) -> None:
    """Each example request's parsed plan and the response `f_plan` makes of it."""
    for example in EXAMPLES:
        parsed = anchored.parse(example)
        response = respond(parsed.plan, example.seed_notes, example.seed_durations_beats)
        notes = " ".join(f"{n.pitch}@{n.onset_beats:g}{n.hand[0].upper()}" for n in response.plan.notes)
        p = parsed.plan
        print(
            f"example {example.instruction!r} seed {' '.join(example.seed_notes)} blocked {list(example.occluded + example.vibrating)}: "
            f"style {p.style}, {p.tempo_bpm:.0f} BPM {p.meter} {p.key}, role {p.robot_role}, {p.dynamics} -> {response.operation}: {notes} "
            f"(S_sem {response.scores['S_sem']:.2f} S_mus {response.scores['S_mus']:.2f} S_nov {response.scores['S_nov']:.2f} C_phy {response.scores['C_phy']:.2f})"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--bank", type=Path, default=Path("datasets/anchors"))
    parser.add_argument("--calls", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    logging.getLogger("copolicy.planner").setLevel(logging.ERROR)  # the random model falls back on every call
    bank = AnchorBank.load(args.bank)
    anchored = AnchoredParser(bank)
    time_parsers(bank, anchored, EXAMPLES[0], args.calls)
    time_cold_cli(args.bank, EXAMPLES[0])
    time_service(anchored, EXAMPLES[0], args.calls)
    print_examples(anchored)


if __name__ == "__main__":
    main()
