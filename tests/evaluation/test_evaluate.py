import json

import pyarrow.parquet as pq
import pytest

from evaluation.config import EvaluateConfig
from evaluation.controller_spec import ControllerSpec
from evaluation.evaluate import evaluate

FAST = EvaluateConfig(workers=1, latency_calls=3, latency_warmup=1, bootstrap=100)


def test_expert_evaluation_writes_trials_audio_and_metrics_and_resumes(
    world_config, teleop_config, ablation_scenarios, tmp_path, monkeypatch
):
    out = tmp_path / "expert"
    m = evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, out, FAST, progress=False)
    assert m["n"] == 3 and m["acc_a"]["mean"] == 1.0 and m["acc_t"]["mean"] > 0.95 and m["latency"]["calls"] == 3
    assert set(m["by_group"]) == {"random-position"} and json.loads((out / "metrics.json").read_text())["n"] == 3
    table = pq.read_table(out / "trials.parquet")
    assert table.num_rows == 3 and {"scene_json", "acc_a", "acc_t", "label", "realised_mode", "first_call_latency_s"} <= set(
        table.column_names
    )
    assert len(list((out / "audio").glob("*.flac"))) == 3
    # resume: only the missing trial is run again
    (out / "trials" / "00001.json").unlink()
    import evaluation.evaluate as ev

    ran = []
    original = ev.run_one
    monkeypatch.setattr(ev, "run_one", lambda s: ran.append(s.index) or original(s))
    evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, out, FAST, progress=False)
    assert ran == [1]


def test_a_corrupt_finished_trial_is_reported_not_skipped(world_config, teleop_config, ablation_scenarios, tmp_path):
    from infra.outputs import mark_output

    out = tmp_path / "e"
    mark_output(out, "evaluate")  # an interrupted evaluate run's folder
    (out / "trials").mkdir(parents=True)
    (out / "trials" / "00000.json").write_text("{not json")
    with pytest.raises(ValueError, match="00000.json: unreadable finished-trial file"):
        evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, out, FAST, progress=False)


def test_a_checkpoint_evaluates_through_the_cli(tiny_checkpoint, tmp_path, capsys):
    from copolicy.cli import main

    code = main(
        [
            "evaluate",
            "--checkpoint",
            str(tiny_checkpoint),
            "--suite",
            "ablation",
            "--trials",
            "2",
            "--workers",
            "1",
            "--out",
            str(tmp_path / "g"),
            "--no-progress",
        ]
    )
    assert code == 0 and "evaluate: gmp on ablation (n=2)" in capsys.readouterr().out
    rows = pq.read_table(tmp_path / "g" / "trials.parquet").to_pylist()
    assert [r["trial"] for r in rows] == [0, 1] and all(r["controller"] == "gmp" for r in rows)


def test_an_evaluation_never_writes_into_the_checkpoint_it_reads(tiny_checkpoint, capsys):
    from copolicy.cli import main

    before = {p: p.read_bytes() for p in sorted(tiny_checkpoint.rglob("*")) if p.is_file()}
    for out, relation in ((tiny_checkpoint, "is the input"), (tiny_checkpoint / "eval", "lies inside the input")):
        args = ["evaluate", "--checkpoint", str(tiny_checkpoint), "--suite", "ablation", "--trials", "1", "--out", str(out), "--force"]
        assert main(args) == 2
        assert relation in capsys.readouterr().err
    assert {p: p.read_bytes() for p in sorted(tiny_checkpoint.rglob("*")) if p.is_file()} == before
    assert not (tiny_checkpoint / "eval").exists()


def test_cli_errors_name_the_problem(tmp_path, capsys):
    from copolicy.cli import main

    (tmp_path / "run").mkdir()
    assert (
        main(["evaluate", "--checkpoint", str(tmp_path / "run"), "--suite", "ablation", "--trials", "1", "--out", str(tmp_path / "o")]) == 2
    )
    assert "no config.json" in capsys.readouterr().err
    assert main(["evaluate", "--row", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "not in evaluation_rows" in capsys.readouterr().err


def _timing_free(row: dict) -> dict:
    return {k: v for k, v in row.items() if "latency" not in k}


@pytest.mark.heavy
def test_two_worker_processes_give_the_same_trials_as_one(world_config, teleop_config, ablation_scenarios, tmp_path, monkeypatch):
    """Each worker slot JIT-compiles librosa's kernels into a numba cache of its own: two workers
    compiling into one fresh cache folder at once crashed (segfault) and left the run waiting. The
    slots' caches here are fresh (not seeded from the warm cache), so both workers compile at once."""
    from dataclasses import replace

    from evaluation.worker_pool import numba_cache_of_slot

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    serial = evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, tmp_path / "one", FAST, progress=False)
    pooled = evaluate(
        ControllerSpec("expert"),
        ablation_scenarios,
        world_config,
        teleop_config,
        tmp_path / "two",
        replace(FAST, workers=2),
        progress=False,
    )
    rows = [pq.read_table(tmp_path / d / "trials.parquet").to_pylist() for d in ("one", "two")]
    assert [_timing_free(r) for r in rows[0]] == [_timing_free(r) for r in rows[1]]
    assert pooled["acc_a"] == serial["acc_a"] and pooled["acc_t"] == serial["acc_t"]
    assert all(numba_cache_of_slot(slot).name == f"worker-{slot}" and any(numba_cache_of_slot(slot).iterdir()) for slot in (0, 1))


def test_a_worker_that_dies_stops_the_run_with_a_message_and_the_rerun_resumes(world_config, teleop_config, ablation_scenarios, tmp_path):
    import multiprocessing
    import os
    import signal
    import threading
    import time
    from dataclasses import replace

    killed = []

    def kill_first_worker():
        deadline = time.monotonic() + 60
        while not killed and time.monotonic() < deadline:
            for child in multiprocessing.active_children():
                os.kill(child.pid, signal.SIGKILL)
                killed.append(child.pid)
                break
            time.sleep(0.05)

    killer = threading.Thread(target=kill_first_worker)
    killer.start()
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="a trial worker process died .* the same command resumes"):
        evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, out, replace(FAST, workers=2), progress=False)
    killer.join()
    assert killed
    finished = len(list((out / "trials").glob("*.json")))
    metrics = evaluate(ControllerSpec("expert"), ablation_scenarios, world_config, teleop_config, out, FAST, progress=False)
    assert metrics["n"] == len(ablation_scenarios) and finished < len(ablation_scenarios)


@pytest.mark.heavy
def test_a_checkpoint_that_fails_to_load_in_a_worker_stops_the_run(
    world_config, teleop_config, ablation_scenarios, tiny_checkpoint, tmp_path
):
    import shutil
    from dataclasses import replace

    from training.checkpoints import model_dir_of

    broken = tmp_path / "broken"
    shutil.copytree(tiny_checkpoint, broken)
    (model_dir_of(broken) / "model.safetensors").write_bytes(b"not a safetensors file")
    # the worker's load error is re-raised in the parent (the pool is not respawned forever)
    with pytest.raises(Exception, match="deserializing header"):
        evaluate(
            ControllerSpec("policy", str(broken), "gmp"),
            ablation_scenarios,
            world_config,
            teleop_config,
            tmp_path / "out",
            replace(FAST, workers=2),
            progress=False,
        )
    assert not list((tmp_path / "out" / "trials").glob("*.json"))
