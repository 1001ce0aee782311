"""Training-time image augmentation.

`random_shift` (DrQ-style: pad by replication, crop back at a random offset per sample) moves the
whole frame by up to `pad` pixels. For this robot's fixed egocentric camera a small shift is a
small pan/tilt of the camera: the rack, the arms and the room move together, so the strike
target, which is in the robot's frame, is unchanged. It teaches the encoder to place the rack
relative to the arms rather than to the image border, the invariance the camera's own jitter
asks for (`evaluation.perturbed_expert`'s camera_blind rung measures what ignoring it costs).

`random_brightness` scales each sample's frame by one gain drawn uniformly from (low, high): under
the world's diffuse lighting a dimmer or brighter key light scales the rendered colours about so,
which is what the evaluation's dim-light shift changes (issue #36) while the demonstrations'
light intensity spans only 0.5-0.9.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torch.nn import functional as F


def random_shift(images: Tensor, pad: int, generator: torch.Generator) -> Tensor:
    """images (B, C, H, W) or (B, T, C, H, W), any dtype F.pad supports for "replicate" (float);
    each sample (all its time steps alike) shifted by integers in [-pad, pad] on both axes."""
    if pad < 0:
        raise ValueError(f"random_shift: pad must be >= 0, got {pad}")
    if pad == 0:
        return images
    timed = images.ndim == 5
    b = images.shape[0]
    frames = images if timed else images[:, None]
    t, c, h, w = frames.shape[1:]
    padded = F.pad(frames.reshape(b, t * c, h, w), (pad, pad, pad, pad), mode="replicate")
    offsets = torch.randint(0, 2 * pad + 1, (b, 2), generator=generator)
    out = torch.stack([padded[i, :, y : y + h, x : x + w] for i, (y, x) in enumerate(offsets.tolist())])
    out = out.reshape(b, t, c, h, w)
    return out if timed else out[:, 0]


def random_brightness(images: Tensor, low: float, high: float, generator: torch.Generator) -> Tensor:
    """images (B, C, H, W) or (B, T, C, H, W) in [0, 1]; each sample (all its time steps alike)
    multiplied by a gain uniform in [low, high], clipped to [0, 1]."""
    if not 0.0 < low <= high:
        raise ValueError(f"random_brightness: expected 0 < low <= high, got ({low}, {high})")
    if low == high == 1.0:
        return images
    gains = low + (high - low) * torch.rand(images.shape[0], generator=generator)
    return (images * gains.view(-1, *([1] * (images.ndim - 1))).to(images.dtype)).clamp_(0.0, 1.0)
