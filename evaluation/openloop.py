"""`copolicy openloop`: does a checkpoint reproduce the demonstrations' segments, and does it
listen to its conditioning? (A diagnostic beside the closed-loop `evaluate`.)

For every keyframe sample of a dataset split (the pre-action frame, state and note plan of one
demonstration) the checkpoint predicts its segment through the same `PolicyController.act`
path as a closed-loop trial, and is compared with the demonstrated segment tau: (H, 12) rad:

  rmse_rad           per-sample root-mean-square joint error over the compared steps
  input_sensitivity  sqrt(total variance of the predictions across samples) / sqrt(total
                     variance of the demonstrations), summed over (step, joint): ~1 = the
                     prediction varies across samples as much as the data; ~0 = the same
                     segment whatever the input
  arm_agreement      share of samples whose predicted striking arm (the arm with the larger
                     joint excursion from the segment's first step) is the demonstrated one
  touch_error_mm     strike-space checkpoints only: distance (mm) of the predicted tip touch
                     point from the target tube's surface in the sample's recorded scene (a
                     diagnostic read from the dataset's scene record; 0 = touching it); the
                     strike mode itself is free, so this is what a strike must get right;
                     `inside_share` and `signed_p10_p50_p90` keep the sign (< 0: the point lies
                     inside the tube, a strike aimed too deep that pushes; > 0: short or beside it)
  touch_error_by_lead_mm  with `approach=True` (strike space): the same error for the
                     prediction from every frame of the approach (the `refine` samples, which a
                     refine controller re-calls on), median and n per bin of the frame's lead
                     time before the planned contact (s): does a later frame, with the mallet
                     near the rack, place the strike better?
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pipeline.sim.config import WorldConfig
    from pipeline.teleop.config import TeleopConfig


def striking_arm(segment: np.ndarray) -> str:
    """The arm whose joints move most from the first step; segment (T, 12) rad."""
    from pipeline.sim.world import ARMS, arm_slice  # imports mujoco; kept out of CLI start-up

    excursion = np.abs(segment - segment[0]).max(0)
    return max(ARMS, key=lambda arm: float(excursion[arm_slice(arm)].max()))


def compare_segments(predicted: list[np.ndarray], demonstrated: list[np.ndarray]) -> dict:
    """Open-loop metrics from paired segments (T_i, 12) rad; steps beyond the shorter one are dropped."""
    if not predicted or len(predicted) != len(demonstrated):
        raise ValueError(f"need equally many (>= 1) predicted and demonstrated segments, got {len(predicted)} and {len(demonstrated)}")
    steps = min(min(len(p), len(d)) for p, d in zip(predicted, demonstrated))
    pred = np.stack([p[:steps] for p in predicted])
    demo = np.stack([d[:steps] for d in demonstrated])
    rmse = np.sqrt(((pred - demo) ** 2).mean((1, 2)))
    demo_variance = float(demo.var(0).sum())
    sensitivity = float(np.sqrt(pred.var(0).sum() / demo_variance)) if demo_variance > 0 else float("nan")
    agree = [striking_arm(p) == striking_arm(d) for p, d in zip(pred, demo)]
    return {
        "n": len(pred),
        "steps": steps,
        "rmse_rad": {"median": float(np.median(rmse)), "mean": float(rmse.mean()), "per_sample": rmse.round(5).tolist()},
        "input_sensitivity": sensitivity,
        "arm_agreement": float(np.mean(agree)),
    }


def touch_error_m(tip_touch_m: np.ndarray, world, tube: int) -> float:
    """Distance (m) of a tip touch point (3,) from tube `tube`'s surface in `world` (signed: < 0 inside)."""
    from pipeline.teleop.clearance import segment_distance

    reach = world.config.rack.material.outer_radius_m + world.config.arms.tip_radius_m
    return segment_distance(tip_touch_m, world.tube_axis_point(tube, 0.0), world.tube_axis_point(tube, 1.0)) - reach


def predicted_touch_mm(output: np.ndarray, world, tube: int) -> float:
    """Signed distance (mm; < 0 inside) of a predicted strike's touch point (output (1, 8)) from tube `tube` in `world`."""
    from pipeline.teleop.strike import StrikeTarget

    return touch_error_m(StrikeTarget.from_vector(output[0]).tip_touch_m, world, tube) * 1000.0


LEAD_BINS_S = (0.3, 0.4, 0.5, 0.6, 0.7, 1.0)


def openloop(
    checkpoint: Path | str,
    dataset: Path | str,
    split: str = "val",
    max_samples: int | None = None,
    policy: str | None = None,
    world_config: WorldConfig | None = None,
    teleop: TeleopConfig | None = None,
    approach: bool = False,
) -> dict:
    """Predict every keyframe sample of `split` with the checkpoint; returns `compare_segments` + provenance.
    A strike-space checkpoint renders its strikes with the arms of `world_config` (default: WorldConfig()),
    in a world at the nominal scene (the renderer reads only the arm model)."""
    import json

    import pyarrow.parquet as pq
    import torch
    from tqdm import tqdm

    from evaluation.controllers import Observation, PolicyController
    from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, STATE_KEY
    from pipeline.sim.config import WorldConfig
    from pipeline.sim.scene import Scene
    from pipeline.sim.world import ChimeWorld
    from pipeline.teleop.config import TeleopConfig
    from pipeline.teleop.operator import home_pose
    from training.data import SegmentSamples

    world_config, teleop = world_config or WorldConfig(), teleop or TeleopConfig()
    controller = PolicyController(checkpoint, policy, teleop=teleop)
    strike = controller.action_space == "strike"
    samples = SegmentSamples(dataset, split, controller.horizon, "keyframe")
    read_outs = bool(controller.read_out_keys)
    side = (
        {int(r["episode_index"]): r for r in pq.read_table(samples.root / "meta" / "copolicy_episodes.parquet").to_pylist()}
        if strike or read_outs
        else {}
    )
    count = len(samples) if max_samples is None else min(max_samples, len(samples))
    predicted, demonstrated, touch_mm, read_errors = [], [], [], []
    with ChimeWorld(world_config, Scene.nominal(len(world_config.rack.notes))) as world:
        for i in tqdm(range(count), desc=f"openloop {controller.name}", unit="sample", leave=False):
            sample = samples.batch([i])
            frame = (sample[IMAGE_KEY][0].permute(1, 2, 0) * 255.0).round().to(torch.uint8).numpy()
            observation = Observation(frame, sample[STATE_KEY][0].numpy(), sample[ENV_KEY][0].numpy())
            torch.manual_seed(i)  # stochastic samplers (diffusion) are seeded per sample
            controller.begin(world, None)
            output = controller.predict(observation)
            predicted.append(controller.render(output, observation))
            demonstrated.append(sample["action"][0].numpy().astype(np.float64))
            if strike or read_outs:
                row = side[int(sample["episode_index"][0])]
                scene = json.loads(row["scene_json"])
            if read_outs:
                read_errors.append(read_out_errors(controller.read_outs(observation), scene))
            if strike:  # where the predicted touch point is, in the sample's recorded scene
                with ChimeWorld(world_config, Scene.from_dict(scene)) as recorded:
                    recorded.reset(home_pose(teleop))
                    touch_mm.append(predicted_touch_mm(output, recorded, int(row["target_tube"])))
    result = {"checkpoint": str(checkpoint), "policy": controller.name, "split": split, **compare_segments(predicted, demonstrated)}
    if strike:
        signed = np.array(touch_mm)
        errors = np.abs(signed)
        result["touch_error_mm"] = {
            "median": float(np.median(errors)),
            "p90": float(np.percentile(errors, 90)),
            "per_sample": errors.round(3).tolist(),
            "inside_share": float(np.mean(signed < 0.0)),
            "signed_p10_p50_p90": np.percentile(signed, [10, 50, 90]).round(3).tolist(),
        }
    if read_errors:
        result["perception"] = {name: float(np.median([e[name] for e in read_errors])) for name in read_errors[0]}
    if approach:
        if not strike:
            raise ValueError(
                f"{checkpoint}: the approach diagnostic needs a strike-space checkpoint, got action space {controller.action_space!r}"
            )
        result["touch_error_by_lead_mm"] = approach_touch_errors(controller, dataset, split, max_samples, world_config, teleop, side)
    return result


def approach_touch_errors(
    controller, dataset: Path | str, split: str, max_episodes: int | None, world_config: WorldConfig, teleop: TeleopConfig, side: dict
) -> dict:
    """{"<lo>-<hi>s": {"median": mm, "n": frames}} over `LEAD_BINS_S`: the touch error of the
    strike predicted from each approach frame of the split's first `max_episodes` episodes."""
    import json

    import torch

    from evaluation.controllers import Observation
    from pipeline.dataset.layout import ENV_KEY, IMAGE_KEY, ONSET_INDEX, STATE_KEY
    from pipeline.sim.scene import Scene
    from pipeline.sim.world import ChimeWorld
    from pipeline.teleop.operator import home_pose
    from training.data import SegmentSamples

    samples = SegmentSamples(dataset, split, 1, "refine")
    episode_of = samples.dataset.hf_dataset.with_format(None)["episode_index"]
    episodes = list(dict.fromkeys(int(episode_of[i]) for i in samples.indices))[:max_episodes]
    wanted = set(episodes)
    batch = samples.batch([k for k, i in enumerate(samples.indices) if int(episode_of[i]) in wanted])  # decodes only those episodes
    errors: dict[str, list[float]] = {f"{lo:.1f}-{hi:.1f}s": [] for lo, hi in zip(LEAD_BINS_S[:-1], LEAD_BINS_S[1:])}
    for episode in episodes:
        row = side[episode]
        with ChimeWorld(world_config, Scene.from_dict(json.loads(row["scene_json"]))) as recorded:
            recorded.reset(home_pose(teleop))
            for i in np.flatnonzero((batch["episode_index"] == episode).numpy()):
                frame = (batch[IMAGE_KEY][i].permute(1, 2, 0) * 255.0).round().to(torch.uint8).numpy()
                env = batch[ENV_KEY][i].numpy()
                lead = float(env[ONSET_INDEX])
                key = next((k for k, lo, hi in zip(errors, LEAD_BINS_S[:-1], LEAD_BINS_S[1:]) if lo <= lead < hi), None)
                if key is None:
                    continue
                output = controller.predict(Observation(frame, batch[STATE_KEY][i].numpy(), env))
                errors[key].append(abs(predicted_touch_mm(output, recorded, int(row["target_tube"]))))
    return {k: {"median": float(np.median(v)) if v else float("nan"), "n": len(v)} for k, v in errors.items()}


def read_out_errors(read_outs: dict[str, np.ndarray], scene: dict) -> dict[str, float]:
    """Per-sample errors of `PolicyController.read_outs` against a recorded scene (dict): rack
    horizontal / height (mm) and yaw (deg); camera position and look-at (mm, mean over axes)."""
    from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY

    errors = {}
    if AUX_POSE_KEY in read_outs:
        rack = read_outs[AUX_POSE_KEY] - np.array([*scene["rack_offset_m"], scene["rack_yaw_deg"]])
        errors.update(
            rack_horizontal_mm=float(np.hypot(rack[0], rack[1]) * 1000),
            rack_height_mm=float(abs(rack[2]) * 1000),
            rack_yaw_deg=float(abs(rack[3])),
        )
    if AUX_CAMERA_KEY in read_outs:
        camera = np.abs(read_outs[AUX_CAMERA_KEY] - np.array([*scene["camera_offset_m"], *scene["camera_lookat_offset_m"]])) * 1000
        errors.update(camera_position_mm=float(camera[:3].mean()), camera_lookat_mm=float(camera[3:].mean()))
    return errors
