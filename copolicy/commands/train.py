"""`copolicy train`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from copolicy.options import add_force_option, add_params_options, non_negative_int, positive_int, positive_number


def _value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def register(sub: argparse._SubParsersAction) -> None:
    """Add `copolicy train` and `copolicy export`."""
    from training.registry import POLICIES

    p = sub.add_parser(
        "train",
        help="train one policy with one seed on the LeRobot dataset",
        description="AdamW, warm-up + cosine, optional EMA, validation loss, resumable safetensors checkpoints, "
        "metrics.json and curve.csv under --out. With COPOLICY_RESUME_DIR set (`make repro` sets it for each training "
        "stage), the newest checkpoint is also kept there and an empty --out resumes from it. Policies: "
        + ", ".join(f"{k} ({v.description})" for k, v in POLICIES.items()),
    )
    p.add_argument("--policy", required=True, choices=sorted(POLICIES))
    p.add_argument("--dataset", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--ray", metavar="ADDRESS", help="run this training as a Ray task on that cluster (overrides train.ray_address)")
    p.add_argument("--perception", type=Path, help="perception set directory (`copolicy perception`), used when train.perception_batch > 0")
    p.add_argument(
        "--timing",
        type=Path,
        help="write this process's training time (wall s, samples/s) to this JSON file, outside --out (which stages downstream read)",
    )
    p.add_argument("--seed", type=non_negative_int)
    p.add_argument("--steps", type=positive_int)
    p.add_argument("--batch-size", type=positive_int)
    p.add_argument(
        "--train-percent",
        type=int,
        help="train on the first PERCENT %% of the train split's demonstrations (data-scaling curve; default 100)",
    )
    p.add_argument("--device", choices=["cpu", "cuda"])
    p.add_argument(
        "--precision",
        choices=["auto", "fp32", "bf16"],
        help="forward passes in fp32 or under bf16 autocast; auto: bf16 where the device has native bf16 (overrides train.precision)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="policy config field, e.g. mode=chunk, num_components=4 (JSON values)",
    )
    add_params_options(p)
    add_force_option(p)
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(handler=run)

    e = sub.add_parser(
        "export",
        help="export a trained one-pass policy for deployment (ONNX, run with ONNX Runtime)",
        description="Write OUT/model.onnx (the policy's predict_action_chunk on normalised inputs image, state, env_state -> "
        "action), the checkpoint's pre/post-processor files beside it, and OUT/export.json with the shapes and the measured "
        "max |ONNX Runtime - eager| on verification inputs; refused (nothing written) above --tolerance.",
    )
    e.add_argument("--checkpoint", type=Path, required=True, help="a `copolicy train` run or its model/ directory")
    e.add_argument("--format", choices=["onnx"], default="onnx")
    e.add_argument("--out", type=Path, required=True, help="export directory (replaced atomically)")
    e.add_argument("--opset", type=positive_int, default=17)
    e.add_argument("--tolerance", type=positive_number, default=1e-4, help="max abs difference allowed, normalised units")
    e.set_defaults(handler=run_export)


def run(args: argparse.Namespace) -> int:
    """`copolicy train`: one policy and seed into --out (resumes), here or as a Ray task, its timing to --timing."""
    from dataclasses import replace

    from copolicy.params import params_from_args
    from infra.atomic import atomic_write_json
    from infra.resume_store import store_from_env
    from training.trainer import train

    config = params_from_args(args).train
    overrides = dict(config.overrides)
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set {item!r}: expected KEY=VALUE")
        overrides[key] = _value(value)
    changes = {
        k: v
        for k, v in (
            ("policy", args.policy),
            ("seed", args.seed),
            ("steps", args.steps),
            ("batch_size", args.batch_size),
            ("train_percent", args.train_percent),
            ("device", args.device),
            ("precision", args.precision),
            ("ray_address", args.ray),
        )
        if v is not None
    }
    config = replace(config, overrides=overrides, **changes)
    if config.ray_address:
        from training.ray_train import train_on_ray

        metrics = train_on_ray(config.ray_address, args.dataset, args.out, config, args.perception, force=args.force)
    else:
        metrics = train(
            args.dataset,
            args.out,
            config,
            progress=not args.no_progress,
            perception=args.perception,
            force=args.force,
            resume_store=store_from_env(),  # set by `python -m copolicy.repro` (`make repro`) for the stage it runs
        )
    timing = metrics["timing"]
    if args.timing:
        atomic_write_json(args.timing, timing)
    val = "n/a (empty val split)" if metrics["final_val_loss"] is None else f"{metrics['final_val_loss']:.4f}"
    speed = "no steps left to run" if timing["samples_per_s"] is None else f"{timing['samples_per_s']:.1f} samples/s"
    print(
        f"train: {metrics['policy']} seed {metrics['seed']} {metrics['steps']} steps ({metrics['mode']}), train loss {metrics['final_train_loss']:.4f}, "
        f"val loss {val}, {metrics['parameters']:,} parameters, {speed} -> {args.out}"
    )
    return 0


def run_export(args: argparse.Namespace) -> int:
    """`copolicy export`: a checkpoint as ONNX, verified against the eager model."""
    from training.export import ExportConfig, export_onnx

    info = export_onnx(args.checkpoint, args.out, ExportConfig(opset=args.opset, tolerance=args.tolerance))
    print(
        f"export: {info['policy']} -> {args.out}/model.onnx (opset {info['opset']}), max |onnxruntime - eager| "
        f"{info['verified']['max_abs_error']:.2e} over {info['verified']['samples']} inputs"
    )
    return 0
