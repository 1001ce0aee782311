"""Test helpers shared across test modules."""

import datetime as dt

import numpy as np

from pipeline.sim.config import WorldConfig
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import ScriptedOperator, home_pose


def make_world(config: WorldConfig, scene: Scene, teleop: TeleopConfig, seed: int = 0) -> tuple[ChimeWorld, ScriptedOperator]:
    """A reset world and an operator whose obstacle snapshot matches the reset pose."""
    world = ChimeWorld(config, scene)
    world.reset(home_pose(teleop))
    return world, ScriptedOperator(world, teleop, np.random.default_rng(seed))


def run_commands(world: ChimeWorld, commands: np.ndarray) -> list:
    """Step `commands` (T, 12) rad and return the contact events."""
    for q in commands:
        world.step(q)
    return world.events()


def train_killed_after_checkpoint(monkeypatch, step: int, *train_args, **train_kwargs) -> None:
    """`training.trainer.train(*train_args, **train_kwargs)` killed right after its step-`step`
    checkpoint is written (a simulated interruption), the trainer restored afterwards."""
    import pytest

    import training.trainer as trainer

    original = trainer._save_checkpoint

    def crash_after(out, at, *args):
        original(out, at, *args)
        if at == step:
            raise KeyboardInterrupt("simulated kill")

    monkeypatch.setattr(trainer, "_save_checkpoint", crash_after)
    with pytest.raises(KeyboardInterrupt):
        trainer.train(*train_args, **train_kwargs)
    monkeypatch.setattr(trainer, "_save_checkpoint", original)


def fit(policy, batch: dict, steps: int, lr: float = 1e-3) -> list[float]:
    """Adam on one fixed (normalised) batch; the loss after every step."""
    import torch

    optimizer = torch.optim.Adam(policy.parameters(), lr=lr)
    losses = []
    for _ in range(steps):
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    return losses


STUDY_CREATED = dt.datetime(2026, 11, 1, tzinfo=dt.UTC)  # the test studies' creation time: the tests' ratings are dated after it


def make_study(
    tmp_path,
    conditions: tuple[str, ...],
    clips_per_condition: int,
    raters: list[str],
    seconds: float = 0.1,
    brief: str = "",
    seeds: bool = False,
):
    """A rating study under `tmp_path / "study"` from decaying-tone clips whose source file names
    reveal their condition (so the tests can check the study hides it); `seeds`: clip i of every
    condition shares the seed phrase `seed_<i>.wav` (clip i is session i)."""
    import soundfile as sf

    from cocreation.ratings.study import ClipSpec, create_study

    source = tmp_path / "performed"
    source.mkdir()
    clips = []
    t = np.arange(int(seconds * 22050)) / 22050
    for c in conditions:
        for i in range(clips_per_condition):
            path = source / f"{c.replace('/', '_')}_{i}.wav"
            sf.write(path, (0.2 * np.sin(2 * np.pi * (440 + 110 * i) * t) * np.exp(-3 * t)).astype(np.float32), 22050)
            seed = source / f"seed_{i}.wav"
            if seeds and not seed.exists():
                sf.write(seed, (0.2 * np.sin(2 * np.pi * 330 * t)).astype(np.float32), 22050)
            clips.append(ClipSpec(str(path), c, brief=brief.format(i=i), seed_path=str(seed) if seeds else "", group=f"session-{i}"))
    root = tmp_path / "study"
    create_study(root, clips, raters, created=STUDY_CREATED)
    return root


def trial_row(**fields):
    """A `TrialRow` of a clean strike on a 7-tube rack, with `fields` replaced (e.g. acc_a, trial, training_seed)."""
    from evaluation.trial_row import TrialRow

    values = {
        "suite": "default",
        "group": "all",
        "trial": 0,
        "seed": 1001,
        "notes": ["C5", "D5", "E5", "F5", "G5", "A5", "B5"],
        "target_tube": 2,
        "target_note": "E5",
        "hand": "right",
        "velocity": 0.6,
        "onset_s": 0.8,
        "tempo_bpm": 90.0,
        "expert_mode": "front",
        "n_tubes": 7,
        "rack_spacing_m": None,
        "trained_layout": True,
        "scene_json": "{}",
        "distractors_json": "[]",
        "occluded": [],
        "vibrating": [],
        "controller": "gmp",
        "training_seed": 0,
        "mode": "keyframe",
        "success": True,
        "reason": "ok",
        "first_tube": 2,
        "arm_used": "right",
        "impulse_ns": 0.05,
        "strike_time_s": 0.81,
        "timing_error_s": 0.01,
        "heard_notes": ["E5"],
        "detected_hz": 659.3,
        "target_hz": 659.3,
        "acc_a": 1.0,
        "acc_t": 1.0,
        "acc_product": 1.0,
        "label": "none",
        "min_rack_distance_m": 0.0,
        "realised_mode": "front",
        "first_contact_s": 0.002,
        "calls": 1,
        "first_call_latency_s": 0.01,
        "total_call_latency_s": 0.01,
        "n_events": 1,
    }
    return TrialRow(**{**values, **fields})


def small_anchor_config():
    """The `small_bank` fixture's anchor config: 24 anchors from a bounded corpus read (forces the hand-made fill)."""
    from cocreation.anchors.config import AnchorConfig

    return AnchorConfig(count=24, max_tunes_read=40, handmade_share_max=0.5)


def cocreate_on_small_bank(config, world_config, teleop_config, small_bank, out) -> dict:
    """`run_cocreate(config)` with the default rollout over the `small_bank` fixture's bank, into `out`; its summary."""
    from cocreation.study import run_cocreate
    from evaluation.config import RolloutConfig

    return run_cocreate(config, world_config, teleop_config, RolloutConfig(), small_bank[0], small_anchor_config(), out, progress=False)
