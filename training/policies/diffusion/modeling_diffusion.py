"""LeRobot's DiffusionPolicy with a stateless segment call."""

from __future__ import annotations

import torch
from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
from lerobot.utils.constants import OBS_IMAGES
from torch import Tensor


class SegmentDiffusionPolicy(DiffusionPolicy):
    """`predict_action_chunk(batch)` samples the segment (B, n_action_steps, A) from the batch
    alone (LeRobot's version reads its observation queues, filled by `select_action`).
    Observations carry a time axis of `n_obs_steps`, or none when `n_obs_steps == 1`."""

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], noise: Tensor | None = None) -> Tensor:
        batch = dict(batch)
        for key in self.config.input_features:
            value = batch.get(key)
            if value is None:
                continue
            single = value.ndim == (4 if key in self.config.image_features else 2)
            if single:
                if self.config.n_obs_steps != 1:
                    raise ValueError(f"{key}: expected a time axis of n_obs_steps={self.config.n_obs_steps}, got shape {tuple(value.shape)}")
                batch[key] = value.unsqueeze(1)
        if self.config.image_features:
            batch[OBS_IMAGES] = torch.stack([batch[key] for key in self.config.image_features], dim=-4)
        return self.diffusion.generate_actions(batch, noise=noise)
