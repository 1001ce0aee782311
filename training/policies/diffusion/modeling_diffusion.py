"""LeRobot's DiffusionPolicy (ResNet-18 + spatial softmax encoder, FiLM-conditioned 1-D U-Net,
DDPM) with a stateless segment call, the task-space strike target and the training-only read-outs."""

from __future__ import annotations

import torch
from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
from lerobot.utils.constants import ACTION, OBS_IMAGES
from torch import Tensor

from training.policies.diffusion.configuration_diffusion import CopolicyDiffusionConfig
from training.policies.read_outs import ReadOutMixin, full_precision


class SegmentDiffusionPolicy(ReadOutMixin, DiffusionPolicy):
    """`predict_action_chunk(batch)` samples from the batch alone (LeRobot's version reads its
    observation queues, filled by `select_action`): the segment (B, n_action_steps, 12) for
    action_space "joints", the strike (B, 1, 8) for "strike" (the mean of the sampled tiled axis).
    Observations carry a time axis of `n_obs_steps`, or none when `n_obs_steps == 1`.

    The read-outs see the image feature of LeRobot's `DiffusionRgbEncoder` (B, 2 x keypoints),
    captured by a forward hook while the loss is computed, so the image is encoded once a step."""

    config_class = CopolicyDiffusionConfig
    name = "copolicy_diffusion"

    def __init__(self, config: CopolicyDiffusionConfig, **kwargs):
        super().__init__(config, **kwargs)
        self.image_key = next(iter(config.image_features))
        self._init_read_outs(config, self.diffusion.rgb_encoder.feature_dim)
        self._captured: list[Tensor] = []
        self.diffusion.rgb_encoder.register_forward_hook(lambda module, args, output: self._captured.append(output))

    def _scaled(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Images [0, 1] -> [-1, 1]; a time axis on every observation when n_obs_steps == 1."""
        batch = dict(batch)
        for key in self.config.input_features:
            value = batch.get(key)
            if value is None:
                continue
            is_image = key in self.config.image_features
            if value.ndim == (4 if is_image else 2):
                if self.config.n_obs_steps != 1:
                    raise ValueError(
                        f"{key}: expected a time axis of n_obs_steps={self.config.n_obs_steps}, got shape {tuple(value.shape)}"
                    )
                value = value.unsqueeze(1)
            batch[key] = value * 2.0 - 1.0 if is_image else value
        if self.config.image_features:
            batch[OBS_IMAGES] = torch.stack([batch[key] for key in self.config.image_features], dim=-4)
        return batch

    def _tiled(self, batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """The strike (B, 8) or (B, 1, 8) as the U-Net's target (B, horizon, 8), no padding."""
        action = batch[ACTION]
        action = action[:, None] if action.ndim == 2 else action[:, :1]
        horizon = self.config.horizon
        return {
            **batch,
            ACTION: action.expand(-1, horizon, -1),
            "action_is_pad": torch.zeros(action.shape[0], horizon, dtype=torch.bool, device=action.device),
        }

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """DDPM noise-prediction loss on a normalised batch, plus the read-outs' weighted MSEs when
        the batch carries their targets (training batches; validation batches carry none)."""
        batch = self._scaled(batch)
        if self.config.action_space == "strike":
            batch = self._tiled(batch)
        self._captured.clear()
        loss = self.diffusion.compute_loss(batch)
        h = self._captured.pop()
        with full_precision(h):
            aux_loss, info = self.read_out_loss(h.float(), batch)
        return loss + aux_loss, {"diffusion_loss": loss.item(), **info}

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """The image feature (B, 2 x keypoints) of the batch's frame (B, [1,] 3, H, W) in [0, 1]."""
        frame = batch[self.image_key]
        frame = frame[:, -1] if frame.ndim == 5 else frame
        return self.diffusion.rgb_encoder(frame * 2.0 - 1.0)

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], noise: Tensor | None = None) -> Tensor:
        """Sample the action (B, horizon, A) by denoising from `noise` (drawn when None); over the strike, the
        mean over the tiled axis (B, 1, 8)."""
        actions = self.diffusion.generate_actions(self._scaled(batch), noise=noise)
        self._captured.clear()
        if self.config.action_space == "strike":
            return actions.mean(dim=1, keepdim=True)
        return actions
