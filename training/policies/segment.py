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

from training.data import AUX_CAMERA_KEY, AUX_POSE_KEY, AUX_SCALES

AUX_POSE_DIM = len(AUX_SCALES[AUX_POSE_KEY])  # 4: training-only target `aux.rack_pose` (training.data.rack_pose_target)
AUX_CAMERA_DIM = len(AUX_SCALES[AUX_CAMERA_KEY])  # 6: training-only target `aux.camera_pose` (training.data.camera_pose_target)


def full_precision(x: Tensor):
    """A region without autocast on x's device: the heads and losses run in fp32 whatever the
    encoder ran in (`train.precision`)."""
    return torch.autocast(x.device.type, enabled=False)


class SegmentPolicyMixin:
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
        self.fuse = nn.Sequential(nn.Linear(encoder_dim + config.cond_dim, config.fusion_dim), nn.GELU(), nn.Linear(config.fusion_dim, config.fusion_dim), nn.GELU())
        # auxiliary perception losses (training only): linear read-outs of the rack pose and of the
        # camera's jitter from h
        self.aux_pose = nn.Linear(encoder_dim, AUX_POSE_DIM) if getattr(config, "aux_pose_weight", 0.0) > 0 else None
        self.aux_camera = nn.Linear(encoder_dim, AUX_CAMERA_DIM) if getattr(config, "aux_camera_weight", 0.0) > 0 else None

    def get_optim_params(self) -> dict:
        return self.parameters()

    def reset(self) -> None:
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

    def _encode(self, batch: dict[str, Tensor]) -> Tensor:
        """The visual feature h (B, encoder_dim) of the batch's frame."""
        return self.encoder(self._frame(batch))

    def _latent(self, batch: dict[str, Tensor]) -> Tensor:
        h = self._encode(batch)
        with full_precision(h):
            return self._fused(batch, h.float())

    def aux_heads(self) -> list[tuple[str, nn.Module, str, float]]:
        """(name, read-out, batch key, weight) of the auxiliary perception losses this policy has."""
        heads = []
        for name, key, weight in (("aux_pose", AUX_POSE_KEY, "aux_pose_weight"), ("aux_camera", AUX_CAMERA_KEY, "aux_camera_weight")):
            module = getattr(self, name, None)
            if module is not None:
                heads.append((name, module, key, getattr(self.config, weight)))
        return heads

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Loss on a normalised batch; `action` (B, H, A). Each auxiliary read-out (`aux_pose_weight`
        > 0: `aux.rack_pose` (B, 4); `aux_camera_weight` > 0: `aux.camera_pose` (B, 6)) whose target
        the batch carries adds weight x its MSE (validation batches carry none). Under autocast
        (`train.precision: bf16`) the encoder runs in bf16; the head, read-outs and losses in fp32."""
        mean_weight = getattr(self.config, "mean_weight", 0.0)
        heads = self._heads_with_targets(batch)
        if not heads:
            z = self._latent(batch)
            with full_precision(z):
                return self.head.loss(z.float(), batch[ACTION].flatten(1), mean_weight)
        h = self._encode(batch)
        with full_precision(h):
            h = h.float()
            loss, info = self.head.loss(self._fused(batch, h), batch[ACTION].flatten(1), mean_weight)
            aux_loss, aux_info = self._aux_loss(h, batch, heads, "")
        return loss + aux_loss, {**info, **aux_info}

    def _heads_with_targets(self, batch: dict[str, Tensor]) -> list[tuple[str, nn.Module, str, float]]:
        return [h for h in self.aux_heads() if h[2] in batch]

    @staticmethod
    def _aux_loss(h: Tensor, batch: dict[str, Tensor], heads: list, prefix: str) -> tuple[Tensor, dict]:
        """sum of weight x MSE(read-out(h), target) over `heads`, and each MSE as `<prefix><name>_mse`."""
        loss, info = h.new_zeros(()), {}
        for name, module, key, weight in heads:
            term = ((module(h) - batch[key]) ** 2).mean()
            loss = loss + weight * term
            info[f"{prefix}{name}_mse"] = term.item()
        return loss, info

    def perception_loss(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Weighted auxiliary MSEs on a perception batch (frames with `aux.*` targets, no action):
        the read-outs' extra supervision of the image encoder from scenes without demonstrations."""
        heads = self._heads_with_targets(batch)
        if not heads:
            raise ValueError(f"{self.name}: a perception batch needs an auxiliary read-out (aux_pose_weight or aux_camera_weight > 0)")
        h = self.encoder(self._frame(batch))
        with full_precision(h):
            return self._aux_loss(h.float(), batch, heads, "perception_")

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The whole segment (B, H, A) in one forward pass."""
        flat = self.head.predict(self._latent(batch), getattr(self.config, "inference", "mean"))
        return flat.view(flat.shape[0], self.config.horizon, self.action_dim)

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        if getattr(self.config, "action_space", "joints") != "joints":
            raise NotImplementedError(f"{self.name}: a {self.config.action_space!r}-space policy has no per-tick action; "
                                      "execute it with evaluation.controllers.PolicyController (it renders the strike with the arm model)")
        if not self._queue:
            chunk = self.predict_action_chunk(batch)[:, : self.config.n_action_steps]
            self._queue.extend(chunk.transpose(0, 1))
        return self._queue.popleft()
