"""What every copolicy policy shares: the same inputs and one-call segment output.

`SegmentPolicyMixin` (used beside LeRobot's `PreTrainedPolicy`) conditions on
`observation.environment_state` (note plan + constraints) and `observation.state`, fuses them
with a visual feature h, and serves `select_action` from a queue of `n_action_steps` actions of
the predicted segment. Subclasses provide `self.head` and either `self.encoder` (image -> h, the
shared conditioning and fusion from `_init_segment`) or their own `_latent`.
"""

from __future__ import annotations

from collections import deque

import torch
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from torch import Tensor, nn

from training.policies.read_outs import ReadOutMixin, full_precision


class SegmentPolicyMixin(ReadOutMixin):
    """The one-frame segment policy's inputs, conditioning and fusion, the action queue and the read-outs (module
    docstring)."""

    def _init_io(self, config) -> None:
        self.image_key = next(iter(config.image_features))
        self.action_dim = config.action_feature.shape[0]
        self._queue: deque = deque(maxlen=config.n_action_steps)

    def _init_segment(self, config, encoder_dim: int) -> None:
        config.validate_features()
        self._init_io(config)
        state_dim = config.robot_state_feature.shape[0] if config.robot_state_feature is not None else 0
        cond_in = config.env_state_feature.shape[0] + state_dim
        self.cond = nn.Sequential(nn.Linear(cond_in, config.cond_dim), nn.GELU(), nn.Linear(config.cond_dim, config.cond_dim))
        self.fuse = nn.Sequential(
            nn.Linear(encoder_dim + config.cond_dim, config.fusion_dim),
            nn.GELU(),
            nn.Linear(config.fusion_dim, config.fusion_dim),
            nn.GELU(),
        )
        self._init_read_outs(config, encoder_dim)

    def get_optim_params(self) -> dict:
        """Every parameter (one AdamW group)."""
        return self.parameters()

    def reset(self) -> None:
        """Empty the action queue (a new episode)."""
        self._queue.clear()

    @staticmethod
    def _last(x: Tensor) -> Tensor:
        """(B, D) from (B, D) or the last step of (B, T, D)."""
        return x[:, -1] if x.ndim == 3 else x

    def _frame(self, batch: dict[str, Tensor]) -> Tensor:
        """The image (B, C, H, W) in [0, 1], from (B, C, H, W) or (B, T, C, H, W)."""
        image = batch[self.image_key]
        return image[:, -1] if image.ndim == 5 else image

    def _fused(self, batch: dict[str, Tensor], h: Tensor) -> Tensor:
        parts = [batch[OBS_ENV_STATE]]
        if self.config.robot_state_feature is not None:
            parts.append(batch[OBS_STATE])
        cond = torch.cat([self._last(p) for p in parts], -1)
        return self.fuse(torch.cat([h, self.cond(cond)], -1))

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """The visual feature h (B, encoder_dim) of the batch's frame."""
        return self.encoder(self._frame(batch))

    def _latent_and_feature(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """(z, h): the fused latent (B, fusion_dim) the head reads and the image feature
        (B, encoder_dim) the read-outs see, both fp32 (the encoder may run under autocast)."""
        h = self.image_feature(batch)
        with full_precision(h):
            h = h.float()
            return self._fused(batch, h), h

    def _latent(self, batch: dict[str, Tensor]) -> Tensor:
        return self._latent_and_feature(batch)[0]

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Loss on a normalised batch; `action` (B, H, A). Each auxiliary read-out (`aux_pose_weight`
        > 0: `aux.rack_pose` (B, 4); `aux_camera_weight` > 0: `aux.camera_pose` (B, 6)) whose target
        the batch carries adds weight x its MSE (validation batches carry none). Under autocast
        (`train.precision: bf16`) the encoder runs in bf16; the head, read-outs and losses in fp32."""
        z, h = self._latent_and_feature(batch)
        with full_precision(z):
            loss, info = self.head.loss(z.float(), batch[ACTION].flatten(1))
            aux_loss, aux_info = self.read_out_loss(h.float(), batch)
        return loss + aux_loss, {**info, **aux_info}

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The whole segment (B, H, A) in one forward pass."""
        flat = self.head.predict(self._latent(batch))
        return flat.view(flat.shape[0], self.config.horizon, self.action_dim)

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The next joint target (B, 12) from the queue, refilled by one forward pass when empty; joint-space
        policies only."""
        if self.config.action_space != "joints":
            raise NotImplementedError(
                f"{self.name}: a {self.config.action_space!r}-space policy has no per-tick action; "
                "execute it with evaluation.controllers.PolicyController (it renders the strike with the arm model)"
            )
        if not self._queue:
            chunk = self.predict_action_chunk(batch)[:, : self.config.n_action_steps]
            self._queue.extend(chunk.transpose(0, 1))
        return self._queue.popleft()
