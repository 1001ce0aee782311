"""`copolicy publish`."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy publish`."""
    p = sub.add_parser(
        "publish",
        help="push data products to a DVC remote and, optionally, the dataset to a Hub endpoint",
        description=(
            "DVC: push the pipeline's outputs (or --targets) to --remote (default: the DVC default remote; add one with "
            "`dvc remote add -d NAME URL`). Hub: with --hub REPO_ID, upload the LeRobot dataset with LeRobot's push_to_hub "
            "to --endpoint (default https://huggingface.co); needs network and HF_TOKEN, and HF_HUB_OFFLINE unset."
        ),
    )
    p.add_argument("--remote", help="DVC remote name")
    p.add_argument("--targets", nargs="*", help="outputs to push, e.g. datasets/chime datasets/anchors (default: all)")
    p.add_argument("--repo", type=Path, default=Path("."), help="DVC repository root")
    p.add_argument("--hub", metavar="REPO_ID", help="also push the LeRobot dataset to this Hub repo id")
    p.add_argument("--dataset", type=Path, default=Path("datasets/chime"), help="dataset root for --hub")
    p.add_argument("--endpoint", help="Hub endpoint URL (HF_ENDPOINT)")
    p.add_argument("--private", action="store_true")
    p.add_argument("--no-dvc", action="store_true", help="skip the DVC push")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """`copolicy publish`: push the data products to a DVC remote and, when asked, the dataset to a Hub endpoint."""
    from pipeline.publish import dvc_push, push_dataset_to_hub

    if not args.no_dvc:
        n = dvc_push(args.repo, args.targets or None, args.remote)
        print(f"publish: pushed {n} files to DVC remote {args.remote or '(default)'}")
    if args.hub:
        push_dataset_to_hub(args.dataset, args.hub, args.endpoint, args.private)
        print(f"publish: pushed {args.dataset} to {args.endpoint or 'the Hub'} as {args.hub}")
    return 0
