"""Swin window attention with the shifted-window mask built once per feature-map size.

torchvision's `ShiftedWindowAttention` rebuilds the shift mask (nine slice assignments, two
masked fills) and pads/unpads the map on every call; at this project's sizes (a 32 x 32 and a
16 x 16 token map, 4 x 4 windows, batch 1 at control time) that bookkeeping costs about as much as
the attention itself, and in an ONNX export it becomes hundreds of shape nodes. `CachedWindowAttention`
has the same parameters and buffers (checkpoints load unchanged) and computes the same function;
for maps that are a whole number of windows it uses a mask cached per (H, W, device, dtype) and
no padding, otherwise it defers to torchvision.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor
from torchvision.models.swin_transformer import ShiftedWindowAttention

MASKED = -100.0  # torchvision's additive mask between tokens of different shifted regions


def shift_mask(height: int, width: int, window: tuple[int, int], shift: tuple[int, int]) -> Tensor:
    """Additive mask (num_windows, N, N), N = window area: 0 within a region of the cyclically
    shifted map, MASKED across regions. Built in numpy, so a trace (ONNX export) records a constant."""
    wh, ww = window
    region = np.zeros((height, width))
    for i, rows in enumerate((slice(0, -wh), slice(-wh, -shift[0]), slice(-shift[0], None))):
        for j, cols in enumerate((slice(0, -ww), slice(-ww, -shift[1]), slice(-shift[1], None))):
            region[rows, cols] = 3 * i + j
    windows = region.reshape(height // wh, wh, width // ww, ww).transpose(0, 2, 1, 3).reshape(-1, wh * ww)
    return torch.from_numpy(np.where(windows[:, None, :] != windows[:, :, None], MASKED, 0.0).astype(np.float32))


class CachedWindowAttention(ShiftedWindowAttention):
    """`ShiftedWindowAttention` on x (B, H, W, C) -> (B, H, W, C), the shift mask cached."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._masks: dict[tuple, Tensor] = {}

    def _mask(self, height: int, width: int, shift: tuple[int, int], like: Tensor) -> Tensor:
        key = (height, width, shift, like.device, like.dtype)
        if key not in self._masks:
            self._masks[key] = shift_mask(height, width, tuple(self.window_size), shift).to(like.device, like.dtype)
        return self._masks[key]

    def forward(self, x: Tensor) -> Tensor:
        # Plain ints (constants when traced for ONNX: the mask is then a graph constant) and -1 for the batch.
        """Torchvision's shifted-window attention of x (B, H, W, C), with the relative-position index and shift
        mask computed once per shape."""
        height, width, c = (int(d) for d in x.shape[1:])
        wh, ww = self.window_size
        if height % wh or width % ww:
            return super().forward(x)
        shift = (self.shift_size[0] if wh < height else 0, self.shift_size[1] if ww < width else 0)
        if any(shift):
            x = torch.roll(x, shifts=(-shift[0], -shift[1]), dims=(1, 2))
        n, heads, rows, cols = wh * ww, self.num_heads, height // wh, width // ww
        windows = x.reshape(-1, rows, wh, cols, ww, c).permute(0, 1, 3, 2, 4, 5).reshape(-1, n, c)
        q, k, v = F.linear(windows, self.qkv.weight, self.qkv.bias).reshape(-1, n, 3, heads, c // heads).permute(2, 0, 3, 1, 4)
        attn = (q * (c // heads) ** -0.5) @ k.transpose(-2, -1) + self.get_relative_position_bias()
        if any(shift):
            mask = self._mask(height, width, shift, x)  # (nW, N, N), x's dtype as torchvision's (under autocast too)
            attn = (attn.reshape(-1, rows * cols, heads, n, n) + mask[None, :, None]).reshape(-1, heads, n, n)
        attn = F.dropout(torch.softmax(attn, dim=-1), p=self.attention_dropout, training=self.training)
        out = F.linear((attn @ v).transpose(1, 2).reshape(-1, n, c), self.proj.weight, self.proj.bias)
        out = F.dropout(out, p=self.dropout, training=self.training)
        out = out.reshape(-1, rows, cols, wh, ww, c).permute(0, 1, 3, 2, 4, 5).reshape(-1, height, width, c)
        if any(shift):
            out = torch.roll(out, shifts=shift, dims=(1, 2))
        return out
