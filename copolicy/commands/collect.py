"""`copolicy collect`: scripted MuJoCo teleoperation recorded as MCAP."""

from __future__ import annotations

import argparse
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, non_negative_int, positive_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy collect`."""
    p = sub.add_parser(
        "collect",
        help="collect scripted demonstrations into one MCAP file per episode",
        description=(
            "Simulate scripted strikes on a randomised chime rack and record each episode as "
            "DIR/episode_XXXXXX.mcap (camera JPEG frames at the control rate, joint states and "
            "commands in rad, contact events with impulses in N·s, 16-bit audio, metadata) plus "
            "DIR/manifest.json. Re-running resumes: complete episodes are kept."
        ),
    )
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--episodes", type=positive_int, help="total number of episodes (default: the profile's collect.episodes)")
    p.add_argument("--seed", type=non_negative_int, help="collection seed; episode i depends only on (seed, i)")
    add_params_options(p)
    add_force_option(p)
    p.add_argument("--workers", type=positive_int, help="worker processes (default: the profile's collect.workers)")
    p.add_argument("--shard", type=non_negative_int, help="collect only block SHARD of len(collect.shards) equal blocks")
    p.add_argument("--preview", type=Path, metavar="PNG", help="also write a contact sheet of the first episodes' pre-action frames")
    p.add_argument("--preview-count", type=positive_int, default=12, help="episodes on the contact sheet (default 12)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """`copolicy collect`: one shard of the demonstrations as MCAP sessions into --out."""
    from copolicy.params import params_from_args
    from pipeline.record.collect import collect, episode_filename, shard_indices
    from pipeline.record.preview import write_contact_sheet

    if args.preview is not None and args.preview.is_dir():
        raise ValueError(f"--preview {args.preview}: is a folder; expected the path of a PNG file to write")
    params = params_from_args(args)
    episodes = args.episodes if args.episodes is not None else params.collect.episodes
    seed = args.seed if args.seed is not None else params.collect.seed
    workers = args.workers if args.workers is not None else params.collect.workers
    if episodes < 1 or workers < 1:
        raise ValueError(f"--episodes and --workers must be >= 1, got {episodes} and {workers}")
    if args.shard is not None:
        indices = shard_indices(episodes, args.shard, len(params.collect.shards))
    else:
        indices = range(episodes)
    result = collect(args.out, indices, seed, params.world, params.teleop, workers, progress=not args.no_progress, force=args.force)
    print(result.summary_line())
    if args.preview is not None:
        shown = [args.out / episode_filename(i) for i in list(indices)[: args.preview_count]]
        write_contact_sheet(shown, args.preview)
        print(f"collect: contact sheet of {len(shown)} episodes -> {args.preview}")
    return 0
