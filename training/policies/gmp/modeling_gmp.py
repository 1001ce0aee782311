"""GMP policy: h = GSA(O); z = fuse(h, cond(N^r, c, state)); p(tau | z) = mixture of K Gaussians."""

from __future__ import annotations

from collections import deque

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from torch import Tensor, nn

from training.policies.gmp.configuration_gmp import GMPConfig
from training.policies.gsa import GSAEncoder
from training.policies.mdn import MixtureDensityHead, MSEHead


class GMPPolicy(PreTrainedPolicy):
    config_class = GMPConfig
    name = "gmp"

    def __init__(self, config: GMPConfig, **kwargs):
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.image_key = next(iter(config.image_features))
        self.action_dim = config.action_feature.shape[0]
        state_dim = config.robot_state_feature.shape[0] if config.robot_state_feature is not None else 0
        cond_in = config.env_state_feature.shape[0] + state_dim
        self.encoder = GSAEncoder(config.gsa_config())
        self.cond = nn.Sequential(nn.Linear(cond_in, config.cond_dim), nn.GELU(), nn.Linear(config.cond_dim, config.cond_dim))
        self.fuse = nn.Sequential(nn.Linear(self.encoder.out_dim + config.cond_dim, config.fusion_dim), nn.GELU(), nn.Linear(config.fusion_dim, config.fusion_dim), nn.GELU())
        out_dim = config.horizon * self.action_dim
        if config.head == "mdn":
            self.head = MixtureDensityHead(config.fusion_dim, out_dim, config.num_components, config.min_scale, config.lowrank_rank)
        else:
            self.head = MSEHead(config.fusion_dim, out_dim)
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
        target = batch[ACTION].flatten(1)
        return self.head.loss(self._latent(batch), target, self.config.mean_weight)

    def distribution(self, batch: dict[str, Tensor]):
        """The predicted mixture as a torch.distributions object (mdn head only), for analysis and sampling."""
        if not isinstance(self.head, MixtureDensityHead):
            raise TypeError("distribution() needs the mdn head")
        return self.head.distribution(self._latent(batch))

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """The whole segment (B, H, A) in one forward pass."""
        flat = self.head.predict(self._latent(batch), self.config.inference)
        return flat.view(flat.shape[0], self.config.horizon, self.action_dim)

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        if not self._queue:
            chunk = self.predict_action_chunk(batch)[:, : self.config.n_action_steps]
            self._queue.extend(chunk.transpose(0, 1))
        return self._queue.popleft()
