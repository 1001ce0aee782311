"""Post-command latency and Freq per policy variant, parameter counts, training samples/s.

Latency = preprocess (normalise) + one `predict_action_chunk` call (the strike or the whole segment) +
unnormalise, batch 1, warm, in one process, 1 torch thread; median and p90 over --calls calls
on real dataset frames. Freq = 1 / median. Training samples/s: --train-steps optimiser steps at
batch 16 (2 threads, as the trainer runs). Diffusion rows sample with 100 DDPM / 10 DDIM steps.
One-pass policies are also exported to ONNX (`training.export.export_graph`, verified against
the eager model) and timed through ONNX Runtime (1 intra-op thread) with the same processors:
the `<policy>[onnxruntime]` rows.
Run: `.venv/bin/python benchmarks/latency.py [--dataset datasets/chime] [--calls 60] [--policies gmp,diffusion,diffusion_ddim10,act]`.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import torch

from infra.onnx_runtime import cpu_session
from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, STATE_KEY
from training.data import SegmentSamples
from training.export import export_graph, exportable, run_session
from training.registry import POLICIES
from training.trainer import TrainConfig, build_policy


def latency(policy, pre, post, samples: SegmentSamples, calls: int) -> tuple[float, float]:
    policy.eval()
    times = []
    for i in range(calls + 5):
        batch = samples.batch([i % len(samples)])
        start = time.perf_counter()
        with torch.no_grad():
            post(policy.predict_action_chunk(pre(batch))[:, 0])
        if i >= 5:  # warm-up calls are not counted
            times.append(time.perf_counter() - start)
    return float(np.median(times)), float(np.percentile(times, 90))


def onnx_latency(session, pre, post, samples: SegmentSamples, calls: int) -> tuple[float, float]:
    """As `latency`, with the model call made by an ONNX Runtime session."""
    times = []
    for i in range(calls + 5):
        batch = samples.batch([i % len(samples)])
        start = time.perf_counter()
        b = pre(batch)
        out = run_session(session, *(b[k].numpy() for k in (IMAGE_KEY, STATE_KEY, ENV_KEY)))
        post(torch.from_numpy(out)[:, 0])
        if i >= 5:
            times.append(time.perf_counter() - start)
    return float(np.median(times)), float(np.percentile(times, 90))


def train_rate(policy, pre, samples: SegmentSamples, steps: int, batch_size: int = 16) -> float:
    policy.train()
    optimizer = torch.optim.AdamW(policy.parameters(), lr=1e-4)
    batches = [samples.batch([(s * batch_size + j) % len(samples) for j in range(batch_size)]) for s in range(steps)]
    start = time.perf_counter()
    for batch in batches:
        loss, _ = policy.forward(pre(batch))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return steps * batch_size / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dataset", type=Path, default=Path("datasets/chime"))
    parser.add_argument("--calls", type=int, default=60)
    parser.add_argument("--train-steps", type=int, default=5)
    parser.add_argument(
        "--policies", help="comma-separated registry names (default: all); the summary needs gmp, diffusion, diffusion_ddim10"
    )
    args = parser.parse_args()
    names = args.policies.split(",") if args.policies else list(POLICIES)
    unknown = sorted(set(names) - set(POLICIES))
    if unknown:
        parser.error(f"--policies: unknown {unknown}; known: {sorted(POLICIES)}")
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

    meta = LeRobotDatasetMetadata("copolicy/chime", root=args.dataset)
    rows = []
    for name in names:
        policy, pre, post, config = build_policy(TrainConfig(policy=name), meta)
        if getattr(config, "privileged_pose", False):  # the ladder's reference reads the scene, not a frame: not a policy to time
            continue
        samples = SegmentSamples(
            args.dataset, "val", config.horizon, "keyframe", config.observation_delta_indices, action_key=config.action_key
        )
        torch.set_num_threads(2)
        rate = train_rate(policy, pre, samples, args.train_steps)
        torch.set_num_threads(1)
        med, p90 = latency(policy, pre, post, samples, args.calls)
        params = sum(p.numel() for p in policy.parameters())
        rows.append((name, med, p90, params, rate))
        print(
            f"{name:18s} latency median {med * 1e3:7.2f} ms  p90 {p90 * 1e3:7.2f} ms  Freq {1 / med:7.1f} Hz  {params:>10,} params  train {rate:6.1f} samples/s"
        )
        if exportable(policy):
            with tempfile.TemporaryDirectory() as tmp:
                policy.eval()
                error, _ = export_graph(policy, f"{tmp}/{name}.onnx")
                med, p90 = onnx_latency(cpu_session(f"{tmp}/{name}.onnx", threads=1), pre, post, samples, args.calls)
            rows.append((f"{name}[onnxruntime]", med, p90, params, rate))
            print(
                f"{name + '[onnxruntime]':18s} latency median {med * 1e3:7.2f} ms  p90 {p90 * 1e3:7.2f} ms  Freq {1 / med:7.1f} Hz  "
                f"max |ort - eager| {error:.1e}"
            )
    median = {r[0]: r[1] for r in rows}
    if not {"gmp", "gmp[onnxruntime]", "diffusion", "diffusion_ddim10"} <= set(median):
        return
    print(
        f"({args.calls} calls, batch 1, warm, 1 thread, one call per observation (a strike, or the H x 12 segment); train at 2 threads, batch 16; "
        f"GMP Freq {1 / median['gmp']:.1f} Hz = {median['diffusion'] / median['gmp']:.1f}x Diffusion Policy (DDPM-100), "
        f"{median['diffusion_ddim10'] / median['gmp']:.1f}x DDIM-10; GMP through ONNX Runtime {1 / median['gmp[onnxruntime]']:.1f} Hz = "
        f"{median['diffusion'] / median['gmp[onnxruntime]']:.1f}x DDPM-100, {median['diffusion_ddim10'] / median['gmp[onnxruntime]']:.1f}x DDIM-10)"
    )


if __name__ == "__main__":
    main()
