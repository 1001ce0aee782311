"""What every copolicy policy shares: the same inputs and one-call segment output.

`SegmentPolicyMixin` (used beside LeRobot's `PreTrainedPolicy`) conditions on
`observation.environment_state` (note plan + constraints) and `observation.state`, fuses them
with a visual feature h, and serves `select_action` from a queue of `n_action_steps` actions of
the predicted segment. Subclasses provide `self.encoder` (image -> h) and `self.head`.
"""

from __future__ import annotations

from collections import deque

import torch
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from torch import Tensor, nn


class SegmentPolicyMixin:
    def _init_segment(self, config, encoder_dim: int) -> None:
        config.validate_features()
        self.image_key = next(iter(config.image_features))
        self.action_dim = config.action_feature.shape[0]
        state_dim = config.robot_state_feature.shape[0] if config.robot_state_feature is not None else 0
        cond_in = config.env_state_feature.shape[0] + state_dim
        self.cond = nn.Sequential(nn.Linear(cond_in, config.cond_dim), nn.GELU(), nn.Linear(config.cond_dim, config.cond_dim))
        self.fuse = nn.Sequential(nn.Linear(encoder_dim + config.cond_dim, config.fusion_dim), nn.GELU(), nn.Linear(config.fusion_dim, config.fusion_dim), nn.GELU())
        self._queue: deque = deque(maxlen=config.n_action_steps)

    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
        self._queue.clear()

    def _latent(self, batch: dict[str, Tensor]) -> Tensor:
        image = batch[self.image_key]
        if image.ndim == 5:  # (B, T=1, C, H, W)
            image = image[:, -1]
        parts = [batch[OBS_ENV_STATE]]
        if self.config.robot_state_feature is not None:
            parts.append(batch[OBS_STATE])
        cond = torch.cat([p[:, -1] if p.ndim == 3 else p for p in parts], -1)
        return self.fuse(torch.cat([self.encoder(image), self.cond(cond)], -1))

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Loss on a normalised batch; `action` (B, H, A)."""
        return self.head.loss(self._latent(batch), batch[ACTION].flatten(1), getattr(self.config, "mean_weight", 0.0))

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The whole segment (B, H, A) in one forward pass."""
        flat = self.head.predict(self._latent(batch), getattr(self.config, "inference", "mean"))
        return flat.view(flat.shape[0], self.config.horizon, self.action_dim)

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        if not self._queue:
            chunk = self.predict_action_chunk(batch)[:, : self.config.n_action_steps]
            self._queue.extend(chunk.transpose(0, 1))
        return self._queue.popleft()
