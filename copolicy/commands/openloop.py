"""`copolicy openloop`: a checkpoint's predictions against the demonstrations of a split."""

from __future__ import annotations

import argparse
from pathlib import Path

from copolicy.options import add_params_options, positive_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy openloop`."""
    o = sub.add_parser(
        "openloop",
        help="open-loop check of a checkpoint against the demonstrations of a split",
        description="Predict each keyframe sample's segment and report joint RMSE (rad), input sensitivity and "
        "striking-arm agreement against the demonstration (evaluation/openloop.py).",
    )
    o.add_argument("--checkpoint", type=Path, required=True)
    o.add_argument("--policy", help="registry variant of the checkpoint's policy, e.g. diffusion_ddim10")
    o.add_argument("--dataset", type=Path, default=Path("datasets/chime"))
    o.add_argument("--split", default="val")
    o.add_argument("--samples", type=positive_int, help="only the first N samples of the split")
    o.add_argument("--threads", type=positive_int, default=1, help="torch threads")
    o.add_argument(
        "--approach", action="store_true", help="strike space: also the touch error of predictions from every approach frame, by lead time"
    )
    o.add_argument("--out", type=Path, help="write the metrics JSON here")
    add_params_options(o)
    o.set_defaults(handler=run_openloop)


def run_openloop(args: argparse.Namespace) -> int:
    """`copolicy openloop`: a checkpoint's open-loop errors on a dataset split, into --out."""
    import torch

    from infra.atomic import atomic_write_json

    torch.set_num_threads(args.threads)
    from copolicy.params import params_from_args
    from evaluation.openloop import openloop

    params = params_from_args(args)
    result = openloop(args.checkpoint, args.dataset, args.split, args.samples, args.policy, params.world, params.teleop, args.approach)
    if args.out:
        atomic_write_json(args.out, result)
    print(
        f"openloop: {result['policy']} on {args.split} (n={result['n']}): joint RMSE median {result['rmse_rad']['median']:.3f} rad, "
        f"input sensitivity {result['input_sensitivity']:.2f}, striking arm agrees {result['arm_agreement']:.0%}"
        + (f", touch point {result['touch_error_mm']['median']:.1f} mm from the tube (median)" if "touch_error_mm" in result else "")
        + (", read-out " + ", ".join(f"{k} {v:.2f}" for k, v in result["perception"].items()) if "perception" in result else "")
        + (
            "; touch point by lead time "
            + ", ".join(f"{k} {v['median']:.1f} mm (n={v['n']})" for k, v in result["touch_error_by_lead_mm"].items())
            if "touch_error_by_lead_mm" in result
            else ""
        )
        + (f" -> {args.out}" if args.out else "")
    )
    return 0
