"""`copolicy build` and `copolicy dataset info`."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from copolicy.options import add_force_option, add_params_options


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy build`, `copolicy perception` and `copolicy dataset info`."""
    p = sub.add_parser(
        "build",
        help="convert collected MCAP sessions into a LeRobot v3 dataset",
        description=(
            "Validate every session under RAW (manifests, frame counts, timestamps, NaN, joint limits in rad) "
            "and write a LeRobot v3 dataset (AV1 video at the control rate, 12 joint states/actions in rad, "
            "53-d environment state = note plan + constraints) with splits by scene, a side table of "
            "per-episode metadata and a dataset card. Built in a temp dir and swapped in when complete."
        ),
    )
    p.add_argument("--raw", type=Path, required=True, help="directory with collected sessions (searched recursively)")
    p.add_argument("--out", type=Path, required=True, help="dataset root to write (replaced atomically)")
    add_params_options(p)
    add_force_option(p)
    p.add_argument("--repo-id", help="dataset repo id (default: params build.repo_id)")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run_build)

    s = sub.add_parser(
        "perception",
        help="render the perception set: pre-action frames of many scenes with their records",
        description=(
            "Draw params perception.scenes scenes from the world's randomisation (seed perception.seed, a stream "
            "no collection or suite uses), render each one's pre-action ego frame (arms at home) and write "
            "frames.safetensors + scenes.json + card.json to OUT, for the training-only perception losses "
            "(train.perception_batch)."
        ),
    )
    s.add_argument("--out", type=Path, required=True, help="directory to write (replaced atomically)")
    add_params_options(s)
    add_force_option(s)
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(handler=run_perception)

    d = sub.add_parser("dataset", help="inspect a built dataset")
    dsub = d.add_subparsers(dest="dataset_command", required=True, metavar="ACTION")
    info = dsub.add_parser("info", help="episodes, frames, fps, features with shapes, splits, mode/arm histograms, stats")
    info.add_argument("root", type=Path)
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(handler=run_info)


def run_build(args: argparse.Namespace) -> int:
    """`copolicy build`: the LeRobot dataset from the raw sessions."""
    from dataclasses import replace

    from copolicy.params import params_from_args
    from pipeline.dataset.build import build_dataset

    config = params_from_args(args).build
    if args.repo_id:
        config = replace(config, repo_id=args.repo_id)
    report = build_dataset(args.raw, args.out, config, progress=not args.no_progress, force=args.force)
    print(report.summary_line())
    return 0


def run_perception(args: argparse.Namespace) -> int:
    """`copolicy perception`: the perception set into --out, and its time (s, ms a scene) printed."""
    from copolicy.params import params_from_args
    from pipeline.dataset.perception import write_perception_set

    params = params_from_args(args)
    start = time.perf_counter()
    card = write_perception_set(
        args.out, params.world, params.teleop, params.perception, params.build.vcodec, progress=not args.no_progress, force=args.force
    )
    seconds = time.perf_counter() - start
    print(
        f"perception: {card['scenes']} scenes (seed {card['seed']}) -> {args.out} in {seconds:.1f} s "
        f"({1000 * seconds / max(1, card['scenes']):.1f} ms/scene)"
    )
    return 0


def run_info(args: argparse.Namespace) -> int:
    """`copolicy dataset info`: a dataset's sizes, features, splits and statistics, as text or JSON."""
    from pipeline.dataset.info import dataset_info, format_info

    info = dataset_info(args.root)
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0
