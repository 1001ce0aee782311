"""BC baselines: a visual encoder, the shared conditioning, and an MSE head over the segment."""

from __future__ import annotations

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from torch import Tensor, nn
from torchvision.models import resnet18

from training.policies.bc.configuration_bc import BCConfig
from training.policies.mdn import MSEHead
from training.policies.segment import SegmentPolicyMixin

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class ResNetEncoder(nn.Module):
    """RH20T-style: ResNet-18 (torchvision, no pretrained weights) -> 512-d pooled feature."""

    def __init__(self, image_size: int):
        super().__init__()
        net = resnet18(weights=None)
        net.fc = nn.Identity()
        self.net, self.image_size, self.out_dim = net, image_size, 512
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN)[None, :, None, None], persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD)[None, :, None, None], persistent=False)

    def forward(self, image: Tensor) -> Tensor:
        """The ResNet-18 feature (B, 512) of images (B, 3, H, W) in [0, 1], resized and ImageNet-normalised."""
        image = nn.functional.interpolate(image, size=(self.image_size,) * 2, mode="bilinear", align_corners=False)
        return self.net((image - self.mean) / self.std)


class TokenEncoder(nn.Module):
    """DROID-adapted: non-overlapping patch tokens + learned positions + transformer encoder, CLS out."""

    def __init__(self, config: BCConfig):
        super().__init__()
        d, n = config.token_dim, (config.image_size // config.patch_size) ** 2
        self.image_size = config.image_size
        self.patch = nn.Conv2d(3, d, config.patch_size, config.patch_size)
        self.cls = nn.Parameter(torch.zeros(1, 1, d))
        self.pos = nn.Parameter(torch.randn(1, n + 1, d) * 0.02)
        layer = nn.TransformerEncoderLayer(d, config.token_heads, 4 * d, dropout=0.0, batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, config.token_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(d)
        self.out_dim = d

    def forward(self, image: Tensor) -> Tensor:
        """The class-token feature (B, d) of a transformer over the image's patch tokens (DROID-adapted BC)."""
        image = nn.functional.interpolate(image, size=(self.image_size,) * 2, mode="bilinear", align_corners=False)
        tokens = self.patch(image).flatten(2).transpose(1, 2)
        tokens = torch.cat([self.cls.expand(tokens.shape[0], -1, -1), tokens], 1) + self.pos
        return self.norm(self.encoder(tokens)[:, 0])


ENCODER_CLASSES = {"resnet": lambda c: ResNetEncoder(c.image_size), "tokens": TokenEncoder}


class BCPolicy(SegmentPolicyMixin, PreTrainedPolicy):
    """Behaviour cloning baseline: a ResNet-18 or patch-token encoder, the shared conditioning and an MSE head
    over the segment (or the strike)."""

    config_class = BCConfig
    name = "bc"

    def __init__(self, config: BCConfig, **kwargs):
        PreTrainedPolicy.__init__(self, config)
        self.config = config
        self.encoder = ENCODER_CLASSES[config.encoder](config)
        self._init_segment(config, self.encoder.out_dim)
        self.head = MSEHead(config.fusion_dim, config.horizon * self.action_dim)
