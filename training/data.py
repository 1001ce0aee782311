"""Training samples from the LeRobot dataset: splits from meta/splits.json, keyframe, chunk or refine mode."""

from __future__ import annotations

import json
import math
from pathlib import Path

import torch

from pipeline.dataset.layout import ENV_KEY, ONSET_INDEX
from training.policies.segment_config import MODES, REFINE_LEAD_S

AUX_POSE_KEY = "aux.rack_pose"
AUX_CAMERA_KEY = "aux.camera_pose"
AUX_TARGET_KEY = "aux.target_tube"
RACK_OFFSET_SCALE_M, RACK_YAW_SCALE_DEG = 0.025, 8.0
CAMERA_POSITION_SCALE_M, CAMERA_LOOKAT_SCALE_M = 0.008, 0.015
TARGET_TUBE_SCALE_M = 0.1  # the tubes of the widest layout lie within about +-0.27 m of the rack's centre
AUX_SCALES = {  # target unit -> physical unit (m, m, m, deg; m x 6; m x 2), per auxiliary key
    AUX_POSE_KEY: (RACK_OFFSET_SCALE_M,) * 3 + (RACK_YAW_SCALE_DEG,),
    AUX_CAMERA_KEY: (CAMERA_POSITION_SCALE_M,) * 3 + (CAMERA_LOOKAT_SCALE_M,) * 3,
    AUX_TARGET_KEY: (TARGET_TUBE_SCALE_M,) * 2,
}


def rack_pose_target(scene: dict) -> torch.Tensor:
    """(4,) the recorded rack offset x, y, z / 2.5 cm and yaw / 8 deg (about unit scale): the
    training-only target of the auxiliary perception loss."""
    values = [*scene["rack_offset_m"], scene["rack_yaw_deg"]]
    return torch.tensor([v / k for v, k in zip(values, AUX_SCALES[AUX_POSE_KEY])], dtype=torch.float32)


def camera_pose_target(scene: dict) -> torch.Tensor:
    """(6,) the recorded camera jitter: position offset xyz / 8 mm, look-at offset xyz / 15 mm
    (about unit scale): the training-only target of the auxiliary camera loss. The camera's
    jitter is what a policy must read off the arms and the room to place the rack in the robot's
    frame (`evaluation.perturbed_expert.rack_seen_from_nominal_camera`)."""
    values = [*scene["camera_offset_m"], *scene["camera_lookat_offset_m"]]
    return torch.tensor([v / k for v, k in zip(values, AUX_SCALES[AUX_CAMERA_KEY])], dtype=torch.float32)


def target_tube_target(episode: dict) -> torch.Tensor:
    """(2,) where the tube of the planned note hangs: its top's x, y in the world frame relative to
    the nominal rack centre (m) / 0.1 m, from an episode's record (`target_tube`, `notes`,
    `rack_spacing_m` and the scene's rack offset and yaw; tubes along the crossbar as
    `pipeline.sim.mjcf.tube_y_positions` places them, lowest note at +y). The training-only target
    of the planned-tube read-out: the rack pose says where the rack is, this where the tube that
    sounds the planned note is (issue #36)."""
    scene = episode["scene"]
    n, i = len(episode["notes"]), int(episode["target_tube"])
    along = -(i - (n - 1) / 2.0) * float(episode["rack_spacing_m"])
    yaw = math.radians(scene["rack_yaw_deg"])
    x = scene["rack_offset_m"][0] - math.sin(yaw) * along
    y = scene["rack_offset_m"][1] + math.cos(yaw) * along
    return torch.tensor([x / TARGET_TUBE_SCALE_M, y / TARGET_TUBE_SCALE_M], dtype=torch.float32)


class PerceptionSamples:
    """The perception set (`pipeline.dataset.perception`) as training batches for the auxiliary
    losses: `image_key` (B, 3, H, W) in [0, 1], `aux.rack_pose` (B, 4), `aux.camera_pose` (B, 6)."""

    def __init__(self, root: Path | str, image_key: str):
        from pipeline.dataset.perception import read_perception_set

        frames, scenes = read_perception_set(root)
        if len(frames) == 0:
            raise EmptySplitError(f"{root}: the perception set has no scenes (params perception.scenes is 0)")
        self.image_key = image_key
        self.frames = torch.from_numpy(frames).permute(0, 3, 1, 2).contiguous()  # (N, 3, H, W) uint8
        self.targets = {
            AUX_POSE_KEY: torch.stack([rack_pose_target(s) for s in scenes]),
            AUX_CAMERA_KEY: torch.stack([camera_pose_target(s) for s in scenes]),
        }

    def __len__(self) -> int:
        return len(self.frames)

    def batch(self, positions: list[int]) -> dict[str, torch.Tensor]:
        """Frames (B, 3, H, W) in [0, 1] under the image key and their read-out targets at `positions`."""
        index = torch.as_tensor(positions)
        return {self.image_key: self.frames[index].float() / 255.0, **{k: v[index] for k, v in self.targets.items()}}


def subset_size(n: int, percent: int) -> int:
    """Episodes in the first `percent` % of a split of `n`: ceil(percent / 100 x n), at least one."""
    if not 1 <= percent <= 100:
        raise ValueError(f"percent must be in [1, 100], got {percent}")
    return max(1, math.ceil(percent * n / 100))


class EmptySplitError(ValueError):
    """The requested split has no episodes."""


class SegmentSamples:
    """Indexable samples (frame, state, env state, action segment (H, 12)) of one split.

    keyframe: one sample per episode, its pre-action frame 0 with the whole segment;
    chunk: every frame with the next H actions; refine: every frame at least `refine_lead_s`
    before the planned contact (`target.onset_in_s`), for strike-space policies whose label is the
    same on each frame. Decoded samples are cached (images as uint8).
    `observation_indices` (a policy config's `observation_delta_indices`, e.g. [0] or [-1, 0])
    gives observations a time axis (B, T, ...); None keeps them (B, ...). `action_key` names the
    learned feature, served as `action` (e.g. `action.strike` (8,) for strike-space policies; the
    joint segment then stays available as `action.joints`). `aux_pose` adds `aux.rack_pose` (4,),
    `aux.camera_pose` (6,) and `aux.target_tube` (2,) from `meta/copolicy_episodes.parquet`
    (training targets only; never a policy input). `percent` < 100 keeps the first ceil(percent / 100 x n) episodes of the split
    in its order (ascending episode index, as `copolicy build` writes it; at least one): nested
    subsets, for the data-scaling curve.
    """

    def __init__(
        self,
        root: Path | str,
        split: str,
        horizon: int,
        mode: str,
        observation_indices: list[int] | None = None,
        video_backend: str = "pyav",
        action_key: str = "action",
        aux_pose: bool = False,
        refine_lead_s: float = REFINE_LEAD_S,
        percent: int = 100,
    ):
        from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

        root = Path(root)
        self.root = root
        try:
            splits = json.loads((root / "meta" / "splits.json").read_text())["episodes"]
        except FileNotFoundError:
            raise FileNotFoundError(f"{root}: no meta/splits.json; build the dataset with `copolicy build`") from None
        if split not in splits:
            raise ValueError(f"{root}: split {split!r} not in {sorted(splits)}")
        episodes = splits[split]
        if not episodes:
            raise EmptySplitError(f"{root}: split {split!r} is empty")
        episodes = episodes[: subset_size(len(episodes), percent)]
        self.meta = LeRobotDatasetMetadata("copolicy/chime", root=root)
        if action_key not in self.meta.features:
            raise ValueError(f"{root}: no feature {action_key!r}; rebuild the dataset with `copolicy build`")
        self.action_key = action_key
        fps = self.meta.fps
        deltas = {"action": [k / fps for k in range(horizon)]}
        if observation_indices is not None:
            deltas.update({key: [k / fps for k in observation_indices] for key in self.meta.features if key.startswith("observation")})
        self.dataset = LeRobotDataset("copolicy/chime", root=root, video_backend=video_backend, delta_timestamps=deltas)
        meta_eps = self.meta.episodes
        starts = {int(e): int(s) for e, s in zip(meta_eps["episode_index"], meta_eps["dataset_from_index"])}
        ends = {int(e): int(s) for e, s in zip(meta_eps["episode_index"], meta_eps["dataset_to_index"])}
        self._pose: dict[int, dict[str, torch.Tensor]] = {}
        if aux_pose:
            import pyarrow.parquet as pq

            columns = ["episode_index", "scene_json", "target_tube", "notes", "rack_spacing_m"]
            side = pq.read_table(root / "meta" / "copolicy_episodes.parquet", columns=columns).to_pylist()
            records = {int(r["episode_index"]): {**r, "scene": json.loads(r["scene_json"])} for r in side}
            pose = {
                e: {
                    AUX_POSE_KEY: rack_pose_target(records[e]["scene"]),
                    AUX_CAMERA_KEY: camera_pose_target(records[e]["scene"]),
                    AUX_TARGET_KEY: target_tube_target(records[e]),
                }
                for e in episodes
            }
            self._pose = {i: pose[e] for e in episodes for i in range(starts[e], ends[e])}
        if mode == "keyframe":
            self.indices = [starts[e] for e in episodes]
        elif mode == "chunk":
            self.indices = [i for e in episodes for i in range(starts[e], ends[e])]
        elif mode == "refine":
            onset = torch.stack(list(self.dataset.hf_dataset.with_format("torch")[ENV_KEY]))[:, ONSET_INDEX]
            self.indices = [i for e in episodes for i in range(starts[e], ends[e]) if onset[i] >= refine_lead_s]
        else:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self._cache: dict[int, dict] = {}

    def __len__(self) -> int:
        return len(self.indices)

    def _sample(self, i: int) -> dict:
        index = self.indices[i]
        if index not in self._cache:
            s = {k: v for k, v in self.dataset[index].items() if isinstance(v, torch.Tensor)}
            if self.action_key != "action":
                s["action.joints"], s["action"] = s["action"], s[self.action_key]
            if self._pose:
                s.update(self._pose[index])
            self._cache[index] = {k: (v * 255).round().to(torch.uint8) if k.startswith("observation.images") else v for k, v in s.items()}
        return self._cache[index]

    def batch(self, positions: list[int]) -> dict[str, torch.Tensor]:
        """The samples at `positions` stacked into a batch (images (B, [T,] 3, H, W) in [0, 1], state, env,
        action and targets)."""
        samples = [self._sample(i) for i in positions]
        out = {k: torch.stack([s[k] for s in samples]) for k in samples[0]}
        for k in out:
            if k.startswith("observation.images"):
                out[k] = out[k].float() / 255.0
        return out
