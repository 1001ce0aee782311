"""Trials on a Ray cluster (`ray_head`: a local head on 127.0.0.1 with two CPUs): the same rows as the local run."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import soundfile as sf

from evaluation.config import EvaluateConfig
from evaluation.controller_spec import ControllerSpec
from evaluation.evaluate import evaluate

FAST = EvaluateConfig(workers=1, latency_calls=3, latency_warmup=1, bootstrap=100)
TIMING = ("first_call_latency_s", "total_call_latency_s")


def _rows(out: Path) -> list[str]:
    rows = pq.read_table(out / "trials.parquet").to_pylist()
    return [json.dumps({k: v for k, v in r.items() if k not in TIMING}, sort_keys=True, default=str) for r in rows]


@pytest.mark.xdist_group("ray")  # one head per test session: the Ray tests share an xdist worker
def test_ray_trials_match_the_local_run(ray_head, world_config, teleop_config, ablation_scenarios, tmp_path):
    local = evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, tmp_path / "local", FAST, progress=False)
    on_ray = evaluate(
        ControllerSpec("expert"),
        ablation_scenarios,
        world_config,
        teleop_config,
        tmp_path / "ray",
        dataclasses.replace(FAST, ray_address=ray_head, ray_chunk=2),
        progress=False,
    )
    assert _rows(tmp_path / "ray") == _rows(tmp_path / "local")
    assert on_ray["acc_a"] == local["acc_a"] and on_ray["acc_t"] == local["acc_t"] and on_ray["n"] == len(ablation_scenarios)
    for flac in (tmp_path / "local" / "audio").glob("*.flac"):
        assert np.array_equal(sf.read(flac)[0], sf.read(tmp_path / "ray" / "audio" / flac.name)[0])
    import ray

    assert ray.is_initialized() and ray.cluster_resources().get("CPU") == 2.0  # it ran on the test's head
