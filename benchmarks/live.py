"""The live loop's latency and timing: `cocreation.live.run_live` over the default co-creation
sessions (their seeds synthesised on a 120 BPM grid, their instructions as text), for the
scripted expert and each `--checkpoint NAME=RUN`, with both commit rules. `--slowed-expert MS`
adds the expert with every call padded to MS milliseconds of wall time (repeatable): a timing
proxy for a policy that strikes like the expert but thinks as long as a slow one (e.g. Diffusion
Policy's DDPM-100 call), so the commit and the beat can be read apart from whether it strikes.

Prints per (controller, commit rule): n interactions, mean latency from the end of the seed to
the first robot onset, the share whose first onset is on the next beat (within the tolerance),
the mean beats after that beat, the mean |timing error| of every struck note against its beat,
the median policy call, the share of notes whose motion started late (its call returned after
the command time), notes struck / planned, and seed notes the commit did not hear. One process, 1 torch thread.
Numbers only; no thresholds.

Run: `.venv/bin/python benchmarks/live.py [--checkpoint gmp=runs/train/gmp/0 ...] [--sessions default] [--tempo 120]`.
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import torch

from cocreation.live import COMMIT_RULES, LiveConfig, SlowedController, run_live, synthesize_seed
from cocreation.perform import reachability
from cocreation.planner.parsers import UnanchoredParser
from cocreation.sessions import load_sessions
from copolicy.params import load_params
from evaluation.controller_spec import ControllerSpec
from pipeline.sim.scene import sample_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--checkpoint", action="append", default=[], help="NAME=RUN, e.g. gmp=runs/train/gmp/0 (repeatable)")
    ap.add_argument(
        "--slowed-expert", action="append", type=float, default=[], help="MS: the expert with calls padded to MS ms (repeatable)"
    )
    ap.add_argument("--sessions", default="default")
    ap.add_argument("--tempo", type=float, default=120.0)
    ap.add_argument("--json", help="also write every interaction's timeline here")
    args = ap.parse_args()
    torch.set_num_threads(1)
    params = load_params("params.yaml")
    world, teleop = params.world, params.teleop
    specs = {"expert": ControllerSpec("expert")}
    for item in args.checkpoint:
        name, _, run = item.partition("=")
        specs[name] = ControllerSpec("policy", run, name)
    builders = {name: (lambda spec=spec: spec.build(teleop)) for name, spec in specs.items()}
    for ms in args.slowed_expert:
        builders[f"expert@{ms:.0f}ms"] = lambda ms=ms: SlowedController(ControllerSpec("expert").build(teleop), ms / 1e3)
    sessions = load_sessions(args.sessions).sessions
    parser = UnanchoredParser()
    timelines = []
    print(
        f"{'controller':<12s} {'commit':<10s} {'n':>2s} {'latency s':>9s} {'on next beat':>12s} {'beats late':>10s} {'|error| ms':>10s} {'call ms':>7s} {'late start':>10s} {'struck':>7s} {'unheard':>7s}"
    )
    for name, build in builders.items():
        controller = build()
        for rule in COMMIT_RULES:
            config = LiveConfig(tempo_bpm=args.tempo, commit=rule)
            rows = []
            for i, session in enumerate(sessions):
                scene = sample_scene(
                    world.rack, world.randomization, world.sound.detune_cents_max, np.random.default_rng(np.random.SeedSequence([i, 7]))
                )
                audio, end_s, _ = synthesize_seed(
                    session.seed_notes, session.seed_beats, world, scene, config, np.random.default_rng([i, 11])
                )
                result = run_live(
                    controller,
                    parser,
                    session.instruction,
                    audio,
                    world.physics.audio_rate_hz,
                    end_s,
                    world,
                    teleop,
                    scene,
                    reachability(world, scene, teleop),
                    config,
                    seed=i,
                )
                rows.append(result.timeline)
                timelines.append({"controller": name, "session": session.id, **result.timeline})
            latencies = [r["latency_s"] for r in rows if r["latency_s"] is not None]
            errors = [abs(n["timing_error_s"]) for r in rows for n in r["notes"] if n["timing_error_s"] is not None]
            notes = [n for r in rows for n in r["notes"]]
            late = np.mean([n["start_s"] - n["command_s"] > 0.01 for n in notes])
            print(
                f"{name:<12s} {rule:<10s} {len(rows):2d} {np.mean(latencies) if latencies else float('nan'):9.3f} {np.mean([r['on_next_beat'] for r in rows]):12.2f} "
                f"{np.mean([r['beats_after_target'] for r in rows]):10.2f} {np.mean(errors) * 1e3 if errors else float('nan'):10.0f} "
                f"{np.median([n['call_latency_s'] for n in notes]) * 1e3:7.0f} {late:10.2f} "
                f"{sum(r['notes_struck'] for r in rows):3d}/{sum(len(r['notes']) for r in rows):<3d} {sum(r['seed_notes_missed_by_commit'] for r in rows):7d}"
            )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(timelines, handle, indent=1)


if __name__ == "__main__":
    main()
