"""Training samples from the LeRobot dataset: splits from meta/splits.json, keyframe or chunk mode."""

from __future__ import annotations

import json
from pathlib import Path

import torch


class EmptySplitError(ValueError):
    """The requested split has no episodes."""


class SegmentSamples:
    """Indexable samples (frame, state, env state, action segment (H, 12)) of one split.

    keyframe: one sample per episode, its pre-action frame 0 with the whole segment;
    chunk: every frame with the next H actions. Decoded samples are cached (images as uint8).
    `observation_indices` (a policy config's `observation_delta_indices`, e.g. [0] or [-1, 0])
    gives observations a time axis (B, T, ...); None keeps them (B, ...).
    """

    def __init__(self, root: Path | str, split: str, horizon: int, mode: str, observation_indices: list[int] | None = None, video_backend: str = "pyav"):
        from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata

        root = Path(root)
        try:
            splits = json.loads((root / "meta" / "splits.json").read_text())["episodes"]
        except FileNotFoundError:
            raise FileNotFoundError(f"{root}: no meta/splits.json; build the dataset with `copolicy build`") from None
        if split not in splits:
            raise ValueError(f"{root}: split {split!r} not in {sorted(splits)}")
        episodes = splits[split]
        if not episodes:
            raise EmptySplitError(f"{root}: split {split!r} is empty")
        self.meta = LeRobotDatasetMetadata("copolicy/chime", root=root)
        fps = self.meta.fps
        deltas = {"action": [k / fps for k in range(horizon)]}
        if observation_indices is not None:
            deltas.update({key: [k / fps for k in observation_indices] for key in self.meta.features if key.startswith("observation")})
        self.dataset = LeRobotDataset("copolicy/chime", root=root, video_backend=video_backend, delta_timestamps=deltas)
        meta_eps = self.meta.episodes
        starts = {int(e): int(s) for e, s in zip(meta_eps["episode_index"], meta_eps["dataset_from_index"])}
        ends = {int(e): int(s) for e, s in zip(meta_eps["episode_index"], meta_eps["dataset_to_index"])}
        if mode == "keyframe":
            self.indices = [starts[e] for e in episodes]
        elif mode == "chunk":
            self.indices = [i for e in episodes for i in range(starts[e], ends[e])]
        else:
            raise ValueError(f"mode must be 'keyframe' or 'chunk', got {mode!r}")
        self._cache: dict[int, dict] = {}

    def __len__(self) -> int:
        return len(self.indices)

    def _sample(self, i: int) -> dict:
        index = self.indices[i]
        if index not in self._cache:
            s = self.dataset[index]
            self._cache[index] = {k: (v * 255).round().to(torch.uint8) if k.startswith("observation.images") else v for k, v in s.items() if isinstance(v, torch.Tensor)}
        return self._cache[index]

    def batch(self, positions: list[int]) -> dict[str, torch.Tensor]:
        samples = [self._sample(i) for i in positions]
        out = {k: torch.stack([s[k] for s in samples]) for k in samples[0]}
        for k in out:
            if k.startswith("observation.images"):
                out[k] = out[k].float() / 255.0
        return out
