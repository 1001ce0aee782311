"""Where one closed-loop trial spends its time: a profile of `evaluation.rollout.run_trial`.

Runs --trials trials of a suite (default: the validation suite) for the scripted expert and, with
--checkpoint, for a policy, in this process at 1 torch thread, under cProfile, and prints the
inclusive seconds per trial of each part: the world (MJCF build + compile), the renderer (GL
context), rendering, physics, the controller's `act`, audio synthesis, transcription, the
rest. The same trials are then timed without the profiler, once with a renderer per world and
once with one `SharedRenderer` handed to every world, and their rows compared (the metrics
must be identical). Prints numbers only; no thresholds.

Run: `.venv/bin/python benchmarks/trial.py [--trials 20] [--checkpoint runs/train/gmp/0/model]`.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import time

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import torch

from copolicy.params import load_params
from evaluation.rollout import run_trial
from evaluation.scenarios import expand, load_suite
from evaluation.trial_row import TrialRow

# (part, (file suffix, function name)) of the functions whose inclusive time is reported
PARTS = (
    ("world: MJCF + compile", ("pipeline/sim/world.py", "__init__")),
    ("renderer: GL context", ("renderer.py", "__init__")),
    ("render", ("pipeline/sim/world.py", "render")),
    ("physics", ("pipeline/sim/world.py", "step")),
    ("controller.act", (None, "act")),
    ("synthesis", ("pipeline/sim/audio.py", "synthesize")),
    ("transcription", ("pipeline/music/strike_hearing.py", "hear_strikes")),
)
COMPARED = ("success", "reason", "first_tube", "acc_a", "acc_t", "heard_notes", "label", "realised_mode", "impulse_ns")


def _inclusive(stats: pstats.Stats, suffix: str | None, name: str) -> float:
    total = 0.0
    for (path, _, function), (_, _, _, cumulative, _) in stats.stats.items():  # type: ignore[attr-defined]
        if function != name or (suffix is not None and not path.endswith(suffix)):
            continue
        if suffix is None and not ("controllers" in path or "perturbed_expert" in path):
            continue
        total += cumulative
    return total


def _same_value(x, y) -> bool:
    """Equal, NaN counting as equal to NaN (a missed strike's timing error)."""
    return x == y or (x != x and y != y)


def profile(world, teleop, scenarios, controller, rollout) -> tuple[list[TrialRow], dict[str, float], float]:
    profiler = cProfile.Profile()
    rows = []
    start = time.perf_counter()
    profiler.enable()
    for s in scenarios:
        torch.manual_seed(s.seed % 2**31)
        rows.append(run_trial(world, teleop, s, controller, rollout)[0])
    profiler.disable()
    wall = time.perf_counter() - start
    stats = pstats.Stats(profiler)
    parts = {part: _inclusive(stats, *key) / len(scenarios) for part, key in PARTS}
    return rows, parts, wall / len(scenarios)


def timed_rows(world, teleop, scenarios, controller, rollout, shared: bool) -> tuple[list[TrialRow], float]:
    """(rows, s/trial) without the profiler, each world with its own renderer or all sharing one."""
    from evaluation.rollout import scenario_world
    from pipeline.sim.render import SharedRenderer
    from pipeline.sim.world import ChimeWorld

    template = ChimeWorld(scenario_world(world, scenarios[0]), scenarios[0].scene, scenarios[0].distractors).model
    rows = []
    with SharedRenderer(template, world.camera.height, world.camera.width) as renderer:
        start = time.perf_counter()
        for s in scenarios:
            torch.manual_seed(s.seed % 2**31)
            rows.append(run_trial(world, teleop, s, controller, rollout, renderer=renderer if shared else None)[0])
        wall = time.perf_counter() - start
    return rows, wall / len(scenarios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="validation")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--checkpoint", help="a trained policy's model directory (runs/train/<policy>/<seed>/model)")
    parser.add_argument("--params", default="params.yaml")
    args = parser.parse_args()
    torch.set_num_threads(1)
    p = load_params(args.params)
    scenarios = expand(load_suite(args.suite), p.world, p.teleop, args.trials)
    rollout = p.evaluate.rollout
    from evaluation.controllers import ExpertController, PolicyController

    controllers = [("expert", ExpertController(p.teleop))]
    if args.checkpoint:
        controllers.append(("policy", PolicyController(args.checkpoint, None, teleop=p.teleop)))
    report = {"suite": args.suite, "trials": len(scenarios), "threads": 1, "controllers": {}}
    for name, controller in controllers:
        run_trial(p.world, p.teleop, scenarios[0], controller, rollout)  # warm: imports, first policy call
        _, parts, per_trial = profile(p.world, p.teleop, scenarios, controller, rollout)
        rows, own_per_trial = timed_rows(p.world, p.teleop, scenarios, controller, rollout, shared=False)
        shared_rows, shared_per_trial = timed_rows(p.world, p.teleop, scenarios, controller, rollout, shared=True)
        same = all(all(_same_value(getattr(a, k), getattr(b, k)) for k in COMPARED) for a, b in zip(rows, shared_rows))
        accounted = sum(parts.values())
        print(f"\n{name}: {len(scenarios)} trials of suite {args.suite!r}, 1 thread, cProfile on")
        print(f"{'part':<26}{'s/trial':>10}{'share':>8}")
        for part, seconds in parts.items():
            print(f"{part:<26}{seconds:>10.4f}{seconds / per_trial:>8.1%}")
        print(f"{'rest':<26}{per_trial - accounted:>10.4f}{(per_trial - accounted) / per_trial:>8.1%}")
        print(f"{'total (profiled)':<26}{per_trial:>10.4f}")
        print(
            f"no profiler: own renderer {own_per_trial:.4f} s/trial ({1 / own_per_trial:.2f} trials/s on one core), "
            f"shared renderer {shared_per_trial:.4f} s/trial ({1 / shared_per_trial:.2f} trials/s); identical metrics: {same}"
        )
        report["controllers"][name] = {
            "parts_s": parts,
            "profiled_s_per_trial": per_trial,
            "own_renderer_s_per_trial": own_per_trial,
            "shared_renderer_s_per_trial": shared_per_trial,
            "identical_metrics": same,
        }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
