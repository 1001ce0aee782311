"""Mixture-density head over a whole flattened action segment (paper: L_MDN + lambda·||sum pi_k mu_k - tau||^2).

p(tau | z) = sum_k pi_k N(tau; mu_k, Sigma_k), tau in R^D with D = H x action_dim. Sigma_k is
diagonal (softplus + floor) or diagonal + rank-r (`lowrank_rank` > 0). Components are latent
action modes over the whole segment, not joints.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.distributions import Categorical, Independent, LowRankMultivariateNormal, MixtureSameFamily, Normal


class MixtureDensityHead(nn.Module):
    """K components over the flattened segment (D = `out_dim`) from a latent (B, `in_dim`).
    `mean_weight` (lambda) and `inference` are the defaults of `loss` and `predict`, set from the
    policy's config so that the policy asks the head nothing per call."""

    def __init__(
        self,
        in_dim: int,
        out_dim: int,
        num_components: int = 6,
        min_scale: float = 1e-3,
        lowrank_rank: int = 0,
        mean_weight: float = 0.0,
        inference: str = "mode",
    ):
        super().__init__()
        if num_components < 1 or out_dim < 1:
            raise ValueError(f"num_components and out_dim must be >= 1, got {num_components}, {out_dim}")
        self.out_dim, self.k, self.min_scale, self.rank = out_dim, num_components, min_scale, lowrank_rank
        self.mean_weight, self.inference = mean_weight, inference
        self.logits = nn.Linear(in_dim, num_components)
        self.means = nn.Linear(in_dim, num_components * out_dim)
        self.scales = nn.Linear(in_dim, num_components * out_dim)
        self.factor = nn.Linear(in_dim, num_components * out_dim * lowrank_rank) if lowrank_rank > 0 else None
        nn.init.constant_(self.scales.bias, math.log(math.e - 1.0) - 1.0)  # softplus(b) ~ 0.3 at start

    def parameters_of(self, z: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor | None]:
        """(logits (B, K), means (B, K, D), scales (B, K, D), factor (B, K, D, r) or None)."""
        b = z.shape[0]
        logits = self.logits(z)
        means = self.means(z).view(b, self.k, self.out_dim)
        scales = F.softplus(self.scales(z)).view(b, self.k, self.out_dim) + self.min_scale
        factor = self.factor(z).view(b, self.k, self.out_dim, self.rank) if self.factor is not None else None
        return logits, means, scales, factor

    def distribution(self, z: Tensor) -> MixtureSameFamily:
        """p(tau | z) as a torch distribution over (D,) per row of z (B, in_dim)."""
        logits, means, scales, factor = self.parameters_of(z)
        if factor is None:
            components = Independent(Normal(means, scales), 1)
        else:
            components = LowRankMultivariateNormal(means, factor, scales**2)
        return MixtureSameFamily(Categorical(logits=logits), components)

    @staticmethod
    def diagonal_log_prob(logits: Tensor, means: Tensor, scales: Tensor, target: Tensor) -> Tensor:
        """log sum_k pi_k N(target; mu_k, diag(scales^2)), written out: (B,)."""
        z = (target[:, None, :] - means) / scales
        log_normal = -0.5 * (z**2).sum(-1) - torch.log(scales).sum(-1) - 0.5 * means.shape[-1] * math.log(2 * math.pi)
        return torch.logsumexp(torch.log_softmax(logits, -1) + log_normal, dim=-1)

    def loss(self, z: Tensor, target: Tensor, mean_weight: float | None = None) -> tuple[Tensor, dict]:
        """L = -log p(target)/D + lambda·mean((sum_k pi_k mu_k - target)^2); target (B, D);
        lambda = `mean_weight`, else the head's own."""
        mean_weight = self.mean_weight if mean_weight is None else mean_weight
        dist = self.distribution(z)
        nll = -dist.log_prob(target) / self.out_dim
        expectation = dist.mean
        mse = ((expectation - target) ** 2).mean(-1)
        loss = (nll + mean_weight * mse).mean()
        return loss, {"nll_per_dim": nll.mean().item(), "mean_mse": mse.mean().item()}

    def predict(self, z: Tensor, inference: str | None = None) -> Tensor:
        """One forward pass: the most likely component's mean ('mode') or the mixture mean ('mean'),
        `inference` or else the head's own. (B, D)."""
        inference = self.inference if inference is None else inference
        logits, means, _, _ = self.parameters_of(z)
        if inference == "mean":
            return (torch.softmax(logits, -1)[..., None] * means).sum(1)
        if inference == "mode":
            return means[torch.arange(z.shape[0]), logits.argmax(-1)]
        raise ValueError(f"inference must be 'mode' or 'mean', got {inference!r}")


class MSEHead(nn.Module):
    """Deterministic regression head (the gmp_mse ablation and the BC baselines)."""

    def __init__(self, in_dim: int, out_dim: int):
        super().__init__()
        self.out = nn.Linear(in_dim, out_dim)

    def loss(self, z: Tensor, target: Tensor) -> tuple[Tensor, dict]:
        """Mean squared error of the prediction against `target` (B, D)."""
        mse = ((self.out(z) - target) ** 2).mean()
        return mse, {"mse": mse.item()}

    def predict(self, z: Tensor) -> Tensor:
        """The prediction (B, D)."""
        return self.out(z)
