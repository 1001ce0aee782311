"""Training step time per policy in fp32 and under bf16 autocast (`train.precision`) and for each
AdamW kernel path (`train.adamw_impl`), same run.

One step = the default recipe's optimiser step: a batch of `train.batch_size` demonstration
samples (random shift), plus `train.perception_batch` perception-set frames for the policies
with read-outs, forward, backward, AdamW. The batches are drawn and decoded before the clock
starts, so the numbers are the model's compute alone; the precisions and AdamW paths alternate per
repeat in one process, so machine drift (~2x run to run on this machine) cancels in their ratios.
Run: `.venv/bin/python benchmarks/train_step.py [--dataset datasets/chime] [--perception datasets/perception]
[--policies gmp bc_resnet] [--threads 2] [--steps 8] [--repeats 3] [--precisions fp32] [--adamw loop foreach fused]
[--set image_size=96] [--json OUT]` (`--set`: policy config fields, as `copolicy train --set`; `--json`: the
medians, for benchmarks/cost_model.py).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import torch

from copolicy.params import load_params
from infra.atomic import atomic_write_json
from training.config import ADAMW_IMPLS
from training.data import SegmentSamples
from training.trainer import (
    _batch_positions,
    _perception_samples,
    augment,
    build_policy,
    make_optimizer,
    perception_batch,
    preprocess,
    step_loss,
)


def step_batches(config, policy, pre, policy_config, dataset: Path, perception: Path, steps: int) -> list[tuple[dict, dict | None]]:
    """`steps` (demonstration batch, perception batch or None), drawn, preprocessed and augmented by the trainer's own functions."""
    mode = policy_config.training_stages(config.steps)[0].mode
    views = _perception_samples(policy, perception, config)
    aux = views is not None or getattr(policy_config, "privileged_pose", False)
    samples = SegmentSamples(
        dataset,
        "train",
        policy_config.horizon,
        mode,
        policy_config.observation_delta_indices,
        action_key=policy_config.action_key,
        aux_pose=aux,
    )
    return [
        (
            augment(preprocess(pre, samples.batch(_batch_positions(len(samples), config.batch_size, config.seed, step))), config, step),
            perception_batch(views, config, step),
        )
        for step in range(steps)
    ]


def time_steps(policy, policy_config, batches, config) -> float:
    """Seconds per optimiser step (`training.trainer.step_loss`, backward, AdamW on `config.adamw_impl`'s
    path) over `batches` (one warm-up step first)."""
    optimizer = make_optimizer(policy, policy_config, config.adamw_impl)
    policy.train()

    def step(batch, extra):
        loss = step_loss(policy, batch, extra, config)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    step(*batches[0])
    start = time.perf_counter()
    for batch, extra in batches:
        step(batch, extra)
    return (time.perf_counter() - start) / len(batches)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dataset", type=Path, default=Path("datasets/chime"))
    parser.add_argument("--perception", type=Path, default=Path("datasets/perception"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--policies", nargs="+", default=["gmp", "bc_resnet", "bc_tokens", "diffusion", "gp2e"])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--precisions",
        nargs="+",
        choices=("fp32", "bf16"),
        default=["fp32", "bf16"],
        help="fp32 alone on a CPU without native bf16, where emulated bf16 takes ~10x longer",
    )
    parser.add_argument("--adamw", nargs="+", choices=ADAMW_IMPLS, default=None, help="AdamW paths to compare (default: train.adamw_impl)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="policy config field (JSON value), e.g. image_size=96"
    )
    parser.add_argument("--json", type=Path, help="also write {policy: {precision/adamw: seconds per step}} here")
    args = parser.parse_args()
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    torch.set_num_threads(args.threads)
    overrides = {key: json.loads(value) for key, _, value in (item.partition("=") for item in args.set)}
    base = replace(load_params(args.params).train, overrides=overrides)
    meta = LeRobotDatasetMetadata("copolicy/chime", root=args.dataset)
    print(
        f"training step, batch {base.batch_size} + perception {base.perception_batch}, {args.threads} threads, "
        f"{args.steps} steps x {args.repeats} repeats (median){f', policy fields {overrides}' if overrides else ''}"
    )
    impls = args.adamw or [base.adamw_impl]
    variants = [(precision, impl) for precision in args.precisions for impl in impls]
    results = {}
    for name in args.policies:
        config = replace(base, policy=name, threads=args.threads)
        policy, pre, _, policy_config = build_policy(config, meta)
        batches = step_batches(config, policy, pre, policy_config, args.dataset, args.perception, args.steps)
        times = {v: [] for v in variants}
        for _ in range(args.repeats):
            for precision, impl in variants:
                times[(precision, impl)].append(
                    time_steps(policy, policy_config, batches, replace(config, precision=precision, adamw_impl=impl))
                )
        median = {f"{p}/{i}": statistics.median(t) for (p, i), t in times.items()}
        results[name] = median
        cells = "  ".join(f"{v} {t * 1e3:7.1f} ms/step ({config.batch_size / t:5.1f} samples/s)" for v, t in median.items())
        print(f"{name:18s} {cells}  [{sum(p.numel() for p in policy.parameters()) / 1e6:.1f} M parameters]", flush=True)
    if args.json is not None:
        atomic_write_json(
            args.json,
            {
                "threads": args.threads,
                "batch_size": base.batch_size,
                "perception_batch": base.perception_batch,
                "policy_fields": overrides,
                "seconds_per_step": results,
            },
        )


if __name__ == "__main__":
    main()
