"""GP2E policy: [CLS, task token, state token, patch tokens] -> transformer -> CLS -> MSE segment."""

from __future__ import annotations

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.utils.constants import OBS_ENV_STATE, OBS_STATE
from torch import Tensor, nn

from training.policies.gp2e.configuration_gp2e import GP2EConfig
from training.policies.mdn import MSEHead
from training.policies.segment import SegmentPolicyMixin


class ConvStem(nn.Module):
    """Stride-2 conv + GroupNorm + GELU stages, then a 2x2 patch embedding: (B, 3, S, S) -> (B, (S/2^(n+1))^2, d)."""

    def __init__(self, channels: tuple[int, ...], token_dim: int):
        super().__init__()
        layers, c_in = [], 3
        for c in channels:
            layers += [nn.Conv2d(c_in, c, 3, 2, 1), nn.GroupNorm(8, c), nn.GELU()]
            c_in = c
        layers.append(nn.Conv2d(c_in, token_dim, 2, 2))
        self.net = nn.Sequential(*layers)

    def forward(self, image: Tensor) -> Tensor:
        """Patch tokens (B, N, d) of images (B, 3, H, W)."""
        return self.net(image).flatten(2).transpose(1, 2)


class GP2EPolicy(SegmentPolicyMixin, PreTrainedPolicy):
    """The ManiSkill2 1st-place recipe (GP2E): a convolutional stem's patch tokens and the conditioning attended
    jointly, pre-trained on chunks, fine-tuned on keyframes."""

    config_class = GP2EConfig
    name = "gp2e"

    def __init__(self, config: GP2EConfig, **kwargs):
        PreTrainedPolicy.__init__(self, config)
        self.config = config
        config.validate_features()
        self._init_io(config)
        d = config.token_dim
        grid = config.image_size // 2 ** (len(config.stem_channels) + 1)
        self.stem = ConvStem(config.stem_channels, d)
        self.task_token = nn.Linear(config.env_state_feature.shape[0], d)
        self.state_token = nn.Linear(config.robot_state_feature.shape[0], d) if config.robot_state_feature is not None else None
        n_special = 2 + (self.state_token is not None)
        self.cls = nn.Parameter(torch.zeros(1, 1, d))
        self.pos = nn.Parameter(torch.randn(1, n_special + grid * grid, d) * 0.02)
        layer = nn.TransformerEncoderLayer(d, config.token_heads, 4 * d, dropout=0.0, batch_first=True, norm_first=True)
        self.transformer = nn.TransformerEncoder(layer, config.token_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(d)
        self.fuse = nn.Sequential(nn.Linear(d, config.fusion_dim), nn.GELU())
        self.head = MSEHead(config.fusion_dim, config.horizon * self.action_dim)
        self._init_read_outs(config, grid * grid * d)

    def _latent_and_feature(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """(z, h): the CLS output after joint attention over [CLS, task, state, patches], and the
        image feature the read-outs see: the conv stem's patch-token grid, flattened (B, grid^2 x
        token_dim). The stem is this model's only image-only stage, and a linear read-out of a
        pooled grid could not recover where the rack is, so the grid is kept."""
        patches = self.stem(self._resized(self._frame(batch)))
        tokens = [self.cls.expand(patches.shape[0], -1, -1), self.task_token(self._last(batch[OBS_ENV_STATE]))[:, None]]
        if self.state_token is not None:
            tokens.append(self.state_token(self._last(batch[OBS_STATE]))[:, None])
        x = torch.cat(tokens + [patches], 1) + self.pos
        return self.fuse(self.norm(self.transformer(x)[:, 0])), patches.flatten(1)

    def _resized(self, image: Tensor) -> Tensor:
        return nn.functional.interpolate(image, size=(self.config.image_size,) * 2, mode="bilinear", align_corners=False)

    def image_feature(self, batch: dict[str, Tensor]) -> Tensor:
        """The stem's feature map of the batch's frame, flattened (B, C x h x w): the grid the read-outs see."""
        return self.stem(self._resized(self._frame(batch))).flatten(1)
