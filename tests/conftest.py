"""Shared fixtures. Rendering is headless (EGL) and every world is seeded."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
# One numba cache per pytest-xdist worker: workers compiling librosa's kernels into one fresh
# cache directory at the same time crashed a worker (segfault) in CI.
os.environ["NUMBA_CACHE_DIR"] = os.path.join(
    os.environ.get("NUMBA_CACHE_DIR", os.path.join(".cache", "numba")), os.environ.get("PYTEST_XDIST_WORKER", "main")
)
if os.environ.get("COPOLICY_NUMBA_WARM"):  # set by the Makefile: each cache starts as a copy of the warm one
    from pathlib import Path

    from copolicy.numba_cache import seed

    _own = Path(os.environ["NUMBA_CACHE_DIR"])
    for _target in (_own, _own / "worker-0", _own / "worker-1"):  # this worker's, and its evaluation worker slots'
        seed(_target, Path(os.environ["COPOLICY_NUMBA_WARM"]))

import pytest

from pipeline.sim.config import WorldConfig
from pipeline.teleop.config import TeleopConfig


@pytest.fixture(scope="session")
def world_config() -> WorldConfig:
    return WorldConfig()


@pytest.fixture(scope="session")
def teleop_config() -> TeleopConfig:
    return TeleopConfig()


@pytest.fixture(scope="session")
def collected(tmp_path_factory, world_config, teleop_config):
    """Three real collected episodes (seed 7) shared by the recording tests."""
    from pipeline.record.collect import collect

    out = tmp_path_factory.mktemp("raw")
    result = collect(out, range(3), 7, world_config, teleop_config, workers=1, progress=False)
    return out, result


@pytest.fixture(scope="session")
def built_dataset(collected, tmp_path_factory):
    """A LeRobot dataset built from the three collected episodes."""
    from pipeline.dataset.build import build_dataset
    from pipeline.dataset.config import BuildConfig

    raw, _ = collected
    out = tmp_path_factory.mktemp("ds") / "chime"
    report = build_dataset(raw, out, BuildConfig(split_fractions={"train": 0.34, "val": 0.33, "test": 0.33}), progress=False)
    return out, report


@pytest.fixture(scope="session")
def perception_set(world_config, teleop_config, tmp_path_factory):
    """A real six-scene perception set (frames + recorded scene poses, seed 1)."""
    from pipeline.dataset.config import PerceptionConfig
    from pipeline.dataset.perception import write_perception_set

    out = tmp_path_factory.mktemp("perception") / "set"
    write_perception_set(out, world_config, teleop_config, PerceptionConfig(scenes=6, seed=1), "libsvtav1", progress=False)
    return out


@pytest.fixture(scope="session")
def small_bank(tmp_path_factory):
    """A 24-anchor bank from a bounded corpus read (forces the hand-made fill for rare styles)."""
    from cocreation.anchors.bank import build_bank
    from pipeline.sim.config import DIATONIC7
    from tests.helpers import small_anchor_config

    out = tmp_path_factory.mktemp("anchors")
    stats = build_bank(out, DIATONIC7, small_anchor_config(), progress=False)
    return out, stats


@pytest.fixture(scope="session")
def chunk_batch(built_dataset):
    """A real batch of 4 samples (frame + 16-step action chunk) from the built dataset, with its metadata."""
    import torch
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

    root, _ = built_dataset
    meta = LeRobotDatasetMetadata("copolicy/chime", root=root)
    ds = LeRobotDataset("copolicy/chime", root=root, delta_timestamps={"action": [k / 20 for k in range(16)]}, video_backend="pyav")
    samples = [ds[i] for i in (0, 5, 32, 40)]
    batch = {k: torch.stack([s[k] for s in samples]) for k in samples[0] if isinstance(samples[0][k], torch.Tensor)}
    return meta, batch


@pytest.fixture(scope="session")
def tiny_checkpoint(built_dataset, tmp_path_factory):
    """A real (barely trained) small GMP checkpoint from `copolicy train`'s code path."""
    from training.trainer import TrainConfig, train

    out = tmp_path_factory.mktemp("ckpt") / "gmp"
    small = {"image_size": 64, "swin_dim": 16, "dense_growth": 8, "model_dim": 32, "cond_dim": 32, "fusion_dim": 64}
    train(
        built_dataset[0],
        out,
        TrainConfig(steps=2, batch_size=2, val_every=2, checkpoint_every=2, threads=1, overrides=small),
        progress=False,
    )
    return out


@pytest.fixture(scope="session")
def ablation_scenarios(world_config, teleop_config):
    """The first three trials of the built-in ablation suite."""
    from evaluation.scenarios import expand, load_suite

    return expand(load_suite("ablation"), world_config, teleop_config, max_trials=3)


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def ray_head():
    """The address of a Ray head this test session starts on 127.0.0.1 with two CPUs (`ray start
    --block` in its own temp dir; terminating it stops exactly the processes it started). Ray >= 2.61
    enables token authentication for local clusters: the head and every client of this session
    share a fresh token through RAY_AUTH_MODE / RAY_AUTH_TOKEN_PATH."""
    import secrets
    import subprocess
    import sys
    import tempfile
    import time
    from pathlib import Path

    import ray

    port = _free_port()
    temp_dir = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))  # short: Ray's socket paths must fit 107 characters
    token = temp_dir / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    saved = {k: os.environ.get(k) for k in ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN_PATH", "RAY_worker_niceness")}
    # Ray starts its workers 15 nice levels below the head by default: beside a busy process (CI's
    # smoke pipeline) they then starve, and one 3-trial test took 14-20 min. Workers run as the head does.
    os.environ.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN_PATH=str(token), RAY_worker_niceness="0")
    log = (temp_dir / "head.log").open("w")
    head = subprocess.Popen(
        [
            str(Path(sys.executable).parent / "ray"),
            "start",
            "--head",
            "--block",
            "--node-ip-address",
            "127.0.0.1",
            "--port",
            str(port),
            "--num-cpus",
            "2",
            "--include-dashboard",
            "false",
            "--disable-usage-stats",
            "--temp-dir",
            str(temp_dir),
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    address = f"127.0.0.1:{port}"
    try:
        for _ in range(300):  # the head takes a few seconds to come up (minutes on a loaded machine)
            if head.poll() is not None:
                raise RuntimeError(f"ray start --head exited with {head.returncode}: {(temp_dir / 'head.log').read_text()[-2000:]}")
            try:
                ray.init(address=address, log_to_driver=False)
                break
            except ConnectionError:
                time.sleep(1)
        else:
            raise RuntimeError(f"no Ray head at {address} after 300 s")
        ray.shutdown()  # the code under test connects by itself
        yield address
    finally:
        ray.shutdown()
        head.terminate()
        head.wait(timeout=120)
        log.close()
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def pytest_collection_modifyitems(config, items):
    """Tests marked `heavy` first (in their collected order), then the rest: with `-n 2` the long
    tests start while both workers are free, instead of one of them ending the run alone."""
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)
