"""Dataset card (README.md, Hugging Face format with a YAML header) for the built dataset."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

from pipeline.dataset.layout import ENV_STATE_DIM
from pipeline.sim.constraints import CONSTRAINT_DIM

FEATURE_ROWS = (
    (
        "observation.images.ego",
        "video (AV1)",
        "H×W×3 uint8",
        "egocentric RGB between the arms, one frame per control tick; frame 0 is the pre-action frame O",
    ),
    ("observation.state", "float32", "12", "measured joint positions, rad (left j1–j6, right j1–j6)"),
    ("action", "float32", "12", "commanded joint-position targets, rad; an episode's actions are the segment τ (H×12)"),
    (
        "observation.environment_state",
        "float32",
        str(ENV_STATE_DIM),
        "note plan N^r (target one-hot ×8, velocity, onset_in_s) + constraints c (43), layout below",
    ),
    (
        "action.strike",
        "float32",
        "8",
        "the episode's strike in task space, the same on every frame: arm (+1 left, −1 right), tip touch point x, y, z (m), travel direction x, y, handle pitch, speed (m/s)",
    ),
    ("task", "string", "", "e.g. 'strike E4 with the right arm'"),
)


def rack_sentence(side_rows: list[dict], meta: dict) -> str:
    """What racks the episodes were played on: the one rack, or the layout draws (`world.layouts`)
    with the tube counts and spacings that occurred."""
    layouts = meta.get("world_config", {}).get("layouts", {})
    if not layouts.get("enabled"):
        return f"{len(meta['notes'])} aluminium tubes ({', '.join(meta['notes'])}), {meta['world_config']['rack']['spacing_m'] * 100:.1f} cm apart."
    counts = Counter(len(r["notes"]) for r in side_rows)
    spacings = [r["rack_spacing_m"] * 100 for r in side_rows]
    return (
        f"a rack layout drawn per episode (`world.layouts`: contiguous runs of {', '.join(layouts['pitch_pool'])}, "
        f"{layouts['spacing_m'][0] * 100:.1f}-{layouts['spacing_m'][1] * 100:.1f} cm apart); tube counts "
        + ", ".join(f"{n} tubes: {k} episodes" for n, k in sorted(counts.items()))
        + f"; spacing {min(spacings):.1f}-{max(spacings):.1f} cm. Slot i of `target.tube<i>` is the i-th tube present, lowest pitch first."
    )


def dataset_card(root: Path, config: Any, side_rows: list[dict], meta: dict) -> str:
    """The dataset's README.md (Hugging Face card, YAML front matter first) for the dataset at
    `root`: what it holds, its features, splits, how it was made and what is ground truth.
    `config`: the build config; `side_rows`: the side table's rows; `meta`: the first session's."""
    info = json.loads((root / "meta" / "info.json").read_text())
    return "".join(
        (
            _front_matter(config, info),
            "\n## Features\n",
            _features_section(),
            "\n## Splits\n",
            _splits_section(config, side_rows),
            "\n## How it was made\n",
            _provenance_section(side_rows, meta),
            "\n## What is simulated and what is ground truth\n",
            GROUND_TRUTH_SECTION,
        )
    )


def _hist(counts: Counter) -> str:
    """`key count` pairs in key order: "a 3, b 1"."""
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


def _front_matter(config: Any, info: dict) -> str:
    """The YAML front matter, the title and what one episode is."""
    return f"""---
license: {config.license}
task_categories:
- robotics
tags:
- LeRobot
- copolicy
- simulation
- mujoco
- music
- chime
configs:
- config_name: default
  data_files: data/*/*.parquet
---

# {config.repo_id}

Scripted demonstrations of two 6-DoF arms striking a tuned chime rack in MuJoCo, built by
[copolicy](https://github.com/) `copolicy build` from the raw MCAP sessions of `copolicy collect`.
Each episode is one demonstration d = (O, N^r, c, τ): a pre-action egocentric frame, the target
note, the constraint vector, and the commanded joint segment. LeRobot v3 format
(codebase_version {info.get("codebase_version")}), {info["total_episodes"]} episodes,
{info["total_frames"]} frames at {info["fps"]} fps, robot type `{info.get("robot_type")}`.
"""


def _features_section() -> str:
    """The feature table and the layout of `observation.environment_state`."""
    feature_table = "\n".join(f"| `{k}` | {d} | {s} | {t} |" for k, d, s, t in FEATURE_ROWS)
    return f"""
| key | dtype | shape | meaning |
|---|---|---|---|
{feature_table}

`observation.environment_state` layout: `[0:8]` one-hot target tube (slot = tube index, lowest
pitch first), `[8]` velocity in [0, 1], `[9]` seconds from this frame to the planned contact,
`[10:{10 + CONSTRAINT_DIM}]` c: per tube slot present / reachable_left / reachable_right / occluded /
vibrating, then hand_left, hand_right, tempo_limit_bpm. Names are in `meta/info.json`.

Per-episode metadata (strike mode, arm, velocity, tempo, expert outcome, occluded and vibrating
tubes, full scene parameters) is in `meta/copolicy_episodes.parquet`, keyed by `episode_index`.
"""


def _splits_section(config: Any, side_rows: list[dict]) -> str:
    """How the episodes are split, with the count of each split."""
    splits = Counter(r["split"] for r in side_rows)
    return f"""
By scene (collection seed, episode index), fractions {config.split_fractions}, split seed
{config.split_seed}: {_hist(splits)}. Episodes are stored train first, then val, then test;
`meta/info.json` `splits` gives the index ranges and `meta/splits.json` the lists.
"""


def _provenance_section(side_rows: list[dict], meta: dict) -> str:
    """The world, the operator and its strike recipe (with the experiments behind it), the expert's outcome, the raw sessions."""
    modes = Counter(r["mode"] for r in side_rows)
    arms = Counter(r["arm"] for r in side_rows)
    success = sum(r["expert_success"] for r in side_rows)
    return f"""
- World: {rack_sentence(side_rows, meta)} Bar-law tube lengths on damped ball
  joints, two position-controlled arms with sprung felt mallet heads, per-episode randomisation
  of rack pose, lighting, camera, occluders, residual vibration and detuning.
- Operator: damped-least-squares IK, strike modes drawn at random among the feasible ones
  ({_hist(modes)}); arms {_hist(arms)}. Per-strike jitter scale `strike_jitter` =
  {meta["teleop_config"].get("strike_jitter", 1.0)}, approach time {meta["teleop_config"].get("approach_s")} s, overshoot
  {meta["teleop_config"].get("overshoot_m")} m; the arms' strike reflex `world.arms.recoil`:
  {meta.get("world_config", {}).get("arms", {}).get("recoil", "absent (recorded before it existed)")}.
- Why the drive is planned past the contact with a reflex (experiment E-032): a position-servoed strike
  aimed a few mm too deep stayed on the tube (a push that chokes the note) and one a few mm short
  missed it, so the expert itself lost most strikes with the rack mis-located by 10 mm. With the
  reflex (a touch of the moving mallet head clamps the arm's command behind the pose of the touch
  until the command comes back; proprioception only) the drive runs past the planned contact and
  the strike rebounds within a few ms wherever it meets the tube (copolicy's
  docs/learning-to-strike.md and experiment E-032 for the measured ladder).
  The strike vectors (`action.strike`) are unchanged by it; the joint segments `action` are not.
- Why the demonstrations are consistent (format 2): with the earlier jitter (yaw ±5°, height
  ±4 %, aim ±3 mm, speed ±15 %, timing ±15 ms, approach 0.35–0.55 s) one tube, arm and mode's
  joint waypoints differed by a median 0.10 rad for racks 1 mm apart (`copolicy diagnose ladder`;
  0.003 rad without the jitter), against the ~0.005 rad the expert tolerates; a regression
  averaged incompatible strikes. The discrete strategies
  (arm, strike mode) stay random; within one of them the strike is a smooth function of the
  scene. `action.strike` records each demonstration's strike in task space (arm, tip touch point,
  travel direction, handle pitch, speed), which the operator's own IK renders into `action`.
- Expert outcome (target struck first, audible impulse, nothing else touched, no muting):
  {success}/{len(side_rows)} clean.
- Raw sessions (camera JPEG, joint states/commands, contact events with impulses, 22.05 kHz
  audio) are the MCAP files listed in `source_file`.
"""


GROUND_TRUTH_SECTION = """
Everything is simulated: images are MuJoCo renders (OpenGL, llvmpipe), sound is modal
synthesis from contact impulses. The constraint vector c is **computed from simulator ground
truth** (IK reachability in the true scene, the randomiser's record of occluded and vibrating
tubes), not estimated from pixels. The note plan is the operator's target, not a transcription.
"""
