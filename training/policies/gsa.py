"""Guided-Self-Attention (GSA) visual encoder (paper Fig. "Detailed structure of our GSA model").

Two streams over the same frame O (B, 3, H, W):
- global: a Swin stream (torchvision SwinTransformerBlock + PatchMerging) -> F2 (B, N, Cs),
  projected to queries Q_S;
- local: a DenseNet stream (torchvision _DenseBlock + _Transition) -> F1 (B, C1, h, w), reweighted by
  AWCA (adaptive weighting channel attention) and refined by PSNL (patch-level second-order
  non-local block), projected to keys K_E and values V_E.
Guided attention G = softmax(Q_S K_E^T / sqrt(d_k) + B) V_E with a learned relative-position bias
B, and h = Pool(Con[G ⊙ P_s(A_w(F1)); Avg(F1)]). Both streams end on the same h x w grid.
Ablations: use_swin=False takes the queries from the local stream (plain self-attention);
use_densenet=False takes keys/values and the local term from the Swin stream; use_gsa=False
replaces guided attention by concatenating the pooled streams.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn
from torchvision.models.densenet import _DenseBlock, _Transition
from torchvision.models.swin_transformer import PatchMerging, SwinTransformerBlock

from training.policies.window_attention import CachedWindowAttention

POOLS = ("mean", "keypoints")


@dataclass(frozen=True)
class GSAConfig:
    """GSA encoder sizes: input resolution (px), the Swin and DenseNet streams, the attention width and heads,
    pooling, and the three ablation switches."""

    image_size: int = 128  # frames are resized to image_size x image_size
    swin_dim: int = 32  # channels after the 4x4 patch embedding; doubles at the patch merge
    swin_depths: tuple[int, int] = (2, 2)
    swin_heads: tuple[int, int] = (2, 4)
    window: int = 4
    dense_growth: int = 12
    dense_layers: tuple[int, int] = (3, 3)
    model_dim: int = 64  # d: queries, keys, values
    heads: int = 4
    use_swin: bool = True
    use_densenet: bool = True
    use_gsa: bool = True
    pool: str = "mean"  # Pool of the guided term: "mean" (spatial average) or "keypoints" (spatial soft-argmax, keeps where)

    def __post_init__(self) -> None:
        if self.pool not in POOLS:
            raise ValueError(f"pool must be one of {POOLS}, got {self.pool!r}")
        if self.image_size % 32:
            raise ValueError(f"image_size must be a multiple of 32 (two stride-2 stages after a /4 stem), got {self.image_size}")
        if self.model_dim % self.heads:
            raise ValueError(f"model_dim ({self.model_dim}) must be divisible by heads ({self.heads})")
        if not (self.use_swin or self.use_densenet):
            raise ValueError("at least one of use_swin and use_densenet must be on")

    @property
    def grid(self) -> int:
        """Side of the streams' common token grid: image_size / 8."""
        return self.image_size // 8


class SwinStream(nn.Module):
    """(B, 3, S, S) -> F2 (B, (S/8)^2, 2·swin_dim)."""

    def __init__(self, cfg: GSAConfig):
        super().__init__()
        c = cfg.swin_dim
        self.embed = nn.Sequential(nn.Conv2d(3, c, 4, 4), nn.GroupNorm(1, c))
        self.stage1 = self._stage(c, cfg.swin_heads[0], cfg.swin_depths[0], cfg.window)
        self.merge = PatchMerging(c)
        self.stage2 = self._stage(2 * c, cfg.swin_heads[1], cfg.swin_depths[1], cfg.window)
        self.out_dim = 2 * c

    @staticmethod
    def _stage(dim: int, heads: int, depth: int, window: int) -> nn.Sequential:
        """`depth` Swin blocks on (B, h, w, dim), every second one on windows shifted by half a window."""
        w, half = [window] * 2, [window // 2] * 2
        return nn.Sequential(
            *[SwinTransformerBlock(dim, heads, w, [0, 0] if i % 2 == 0 else half, attn_layer=CachedWindowAttention) for i in range(depth)]
        )

    def forward(self, x: Tensor) -> Tensor:
        """F2 (B, N, Cs): the Swin stream's tokens of images (B, 3, H, W) on the g x g grid."""
        f = self.embed(x).permute(0, 2, 3, 1)  # channels last
        f = self.stage2(self.merge(self.stage1(f)))
        return f.flatten(1, 2)


class DenseStream(nn.Module):
    """(B, 3, S, S) -> F1 (B, C1, S/8, S/8)."""

    def __init__(self, cfg: GSAConfig):
        super().__init__()
        c = 2 * cfg.dense_growth
        self.stem = nn.Sequential(nn.Conv2d(3, c, 3, 2, 1, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True), nn.MaxPool2d(2))
        block1 = _DenseBlock(cfg.dense_layers[0], c, 4, cfg.dense_growth, 0.0)
        c1 = c + cfg.dense_layers[0] * cfg.dense_growth
        trans = _Transition(c1, c1 // 2)
        block2 = _DenseBlock(cfg.dense_layers[1], c1 // 2, 4, cfg.dense_growth, 0.0)
        self.body = nn.Sequential(
            block1, trans, block2, nn.BatchNorm2d(c1 // 2 + cfg.dense_layers[1] * cfg.dense_growth), nn.ReLU(inplace=True)
        )
        self.out_dim = c1 // 2 + cfg.dense_layers[1] * cfg.dense_growth

    def forward(self, x: Tensor) -> Tensor:
        """F1 (B, C1, g, g): the DenseNet stream's feature map of images (B, 3, H, W)."""
        return self.body(self.stem(x))


class AWCA(nn.Module):
    """Adaptive weighting channel attention: s = sigmoid(MLP(a·avg(F) + (1 - a)·max(F))), a learned."""

    def __init__(self, channels: int, reduction: int = 4):
        super().__init__()
        self.mix = nn.Parameter(torch.zeros(1))
        self.mlp = nn.Sequential(
            nn.Linear(channels, max(channels // reduction, 4)), nn.ReLU(inplace=True), nn.Linear(max(channels // reduction, 4), channels)
        )

    def forward(self, f: Tensor) -> Tensor:
        """F1 (B, C, h, w) reweighted per channel from a learned mix of its average and max pools."""
        a = torch.sigmoid(self.mix)
        pooled = a * f.mean((2, 3)) + (1 - a) * f.amax((2, 3))
        return f * torch.sigmoid(self.mlp(pooled))[:, :, None, None]


class PSNL(nn.Module):
    """Patch-level second-order non-local block: P_s(F) = F + gamma·W(A_patch (X Σ_hat)), with A_patch
    the softmax affinity of 2x2-pooled patch descriptors and Σ_hat the normalised channel
    covariance (second-order statistics) of the reduced features X."""

    def __init__(self, channels: int, reduced: int = 16):
        super().__init__()
        self.reduce = nn.Conv2d(channels, reduced, 1)
        self.expand = nn.Conv2d(reduced, channels, 1)
        self.gamma = nn.Parameter(torch.zeros(1))

    def forward(self, f: Tensor) -> Tensor:
        """F (B, C, h, w) plus gamma x a second-order non-local term over its 2 x 2 patches (shape kept)."""
        b, _, h, w = f.shape
        x = self.reduce(f)  # (B, r, h, w)
        patches = nn.functional.avg_pool2d(x, 2)  # (B, r, h/2, w/2)
        p = patches.flatten(2).transpose(1, 2)  # (B, P, r)
        affinity = torch.softmax(p @ p.transpose(1, 2) / p.shape[-1] ** 0.5, dim=-1)  # (B, P, P)
        centred = p - p.mean(1, keepdim=True)
        cov = centred.transpose(1, 2) @ centred / p.shape[1]  # (B, r, r)
        cov = cov / (cov.diagonal(dim1=1, dim2=2).sum(-1)[:, None, None] + 1e-6)
        y = affinity @ (p @ cov)  # (B, P, r)
        y = y.transpose(1, 2).reshape(b, -1, h // 2, w // 2)
        y = nn.functional.interpolate(y, size=(h, w), mode="nearest")
        return f + self.gamma * self.expand(y)


class GuidedAttention(nn.Module):
    """Multi-head softmax(Q K^T / sqrt(d_k) + B) V with a relative-position bias table on a g x g grid."""

    def __init__(self, dim: int, heads: int, grid: int):
        super().__init__()
        self.heads, self.d_k = heads, dim // heads
        self.bias = nn.Parameter(torch.zeros(heads, (2 * grid - 1) ** 2))
        coords = torch.stack(torch.meshgrid(torch.arange(grid), torch.arange(grid), indexing="ij")).flatten(1)  # (2, N)
        rel = coords[:, :, None] - coords[:, None, :] + grid - 1  # (2, N, N)
        self.register_buffer("index", rel[0] * (2 * grid - 1) + rel[1], persistent=False)
        self.out = nn.Linear(dim, dim)

    def forward(self, q: Tensor, k: Tensor, v: Tensor) -> Tensor:
        """G (B, N, d): the queries (B, N, d) attending to keys and values (B, N, d), heads split, with the
        relative-position bias."""
        b, n, d = q.shape
        split = lambda t: t.view(b, -1, self.heads, self.d_k).transpose(1, 2)  # noqa: E731
        # The queries (N x d_k) are scaled instead of the scores (N x N), and the bias is added in place
        # where the dtypes agree (fp32; under bf16 autocast the sum is promoted to fp32, as before):
        # two passes fewer over the (B, heads, N, N) scores, forward and backward (E-055).
        scores = (split(q) * self.d_k**-0.5) @ split(k).transpose(-1, -2)
        bias = self.bias[:, self.index]
        scores = scores.add_(bias) if scores.dtype == bias.dtype else scores + bias
        out = torch.softmax(scores, -1) @ split(v)
        return self.out(out.transpose(1, 2).reshape(b, n, d))


class SpatialSoftmax(nn.Module):
    """Keypoints: per channel the softmax-weighted mean (x, y) in [-1, 1] over a g x g map, with a
    learned temperature. (B, N = g·g, C) tokens -> (B, 2C)."""

    def __init__(self, grid: int):
        super().__init__()
        axis = torch.linspace(-1.0, 1.0, grid)
        ys, xs = torch.meshgrid(axis, axis, indexing="ij")
        self.register_buffer("coords", torch.stack([xs.flatten(), ys.flatten()], -1), persistent=False)  # (N, 2)
        self.log_temperature = nn.Parameter(torch.zeros(1))

    def forward(self, tokens: Tensor) -> Tensor:
        """Keypoints (B, 2C): per channel of tokens (B, N, C) the softmax-weighted mean (x, y) on the grid."""
        weights = torch.softmax(tokens / self.log_temperature.exp(), dim=1)  # (B, N, C)
        return (weights.transpose(1, 2) @ self.coords).flatten(1)  # (B, C, 2) -> (B, 2C)


class GSAEncoder(nn.Module):
    """Frame (B, 3, H, W) in [0, 1] -> h (B, out_dim)."""

    def __init__(self, cfg: GSAConfig):
        super().__init__()
        self.cfg = cfg
        d = cfg.model_dim
        self.swin = SwinStream(cfg) if cfg.use_swin else None
        self.dense = DenseStream(cfg) if cfg.use_densenet else None
        local_dim = self.dense.out_dim if self.dense is not None else self.swin.out_dim
        self.awca = AWCA(local_dim) if self.dense is not None else None
        self.psnl = PSNL(local_dim) if self.dense is not None else None
        query_dim = self.swin.out_dim if self.swin is not None else local_dim
        if cfg.use_gsa:
            self.q = nn.Linear(query_dim, d)
            self.k = nn.Linear(local_dim, d)
            self.v = nn.Linear(local_dim, d)
            self.local = nn.Linear(local_dim, d)
            self.attention = GuidedAttention(d, cfg.heads, cfg.grid)
        self.keypoints = SpatialSoftmax(cfg.grid) if cfg.pool == "keypoints" else None
        pooled = d * (2 if self.keypoints is not None else 1)
        self.out_dim = pooled + local_dim if cfg.use_gsa else query_dim + local_dim

    def forward(self, image: Tensor) -> Tensor:
        """h (B, D) of images (B, 3, H, W) in [0, 1]: the pooled guided term and the average of F1 (or, with
        use_gsa False, the two pooled streams)."""
        if image.shape[-1] != self.cfg.image_size or image.shape[-2] != self.cfg.image_size:
            image = nn.functional.interpolate(image, size=(self.cfg.image_size,) * 2, mode="bilinear", align_corners=False)
        f2 = self.swin(image) if self.swin is not None else None  # (B, N, Cs)
        if self.dense is not None:
            f1 = self.dense(image)  # (B, C1, g, g)
            refined = self.psnl(self.awca(f1)).flatten(2).transpose(1, 2)  # P_s(A_w(F1)) tokens
            avg_f1 = f1.mean((2, 3))
        else:
            refined, avg_f1 = f2, f2.mean(1)
        queries = f2 if f2 is not None else refined
        if not self.cfg.use_gsa:
            return torch.cat([queries.mean(1), avg_f1], -1)
        guided = self.attention(self.q(queries), self.k(refined), self.v(refined))  # G
        gated = guided * self.local(refined)  # G ⊙ P_s(A_w(F1)), (B, N, d)
        pooled = self.keypoints(gated) if self.keypoints is not None else gated.mean(1)
        return torch.cat([pooled, avg_f1], -1)
