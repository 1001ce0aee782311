"""Exponential moving average of a policy's weights, for whichever policy asks for it.

Two schedules: a constant decay (`train.ema_decay`, any policy) or the warm-up schedule of
Diffusion Policy (Chi et al., 2023; their `EMAModel`, after Karras et al.), which a policy config
asks for with `ema_power` > 0:

    decay(step) = clip(1 - (1 + step / ema_inv_gamma) ** -ema_power, 0, ema_max_decay)

so the average follows the weights closely early in training and ever more slowly later
(power 0.75: decay 0.9 after ~20 steps, 0.99 after ~460, 0.999 after ~10,000). The shadow
weights are what `copolicy train` saves as the final model; checkpoints keep both.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class EMASchedule:
    """`power` > 0: the warm-up schedule above; else the constant `decay`."""

    decay: float = 0.0
    power: float = 0.0
    inv_gamma: float = 1.0
    max_decay: float = 0.9999

    def __post_init__(self) -> None:
        if not 0.0 <= self.decay < 1.0:
            raise ValueError(f"ema decay must be in [0, 1), got {self.decay}")
        if self.power < 0 or self.inv_gamma <= 0 or not 0.0 < self.max_decay < 1.0:
            raise ValueError(f"ema schedule: need power >= 0, inv_gamma > 0, 0 < max_decay < 1; got {self}")

    @property
    def enabled(self) -> bool:
        """Whether any averaging happens (a power schedule, or a constant decay > 0)."""
        return self.power > 0 or self.decay > 0

    def at(self, step: int) -> float:
        """The decay applied after optimizer step `step` (1-based)."""
        if self.power == 0:
            return self.decay
        value = 1.0 - (1.0 + step / self.inv_gamma) ** -self.power
        return min(max(value, 0.0), self.max_decay)


def ema_schedule(train_decay: float, policy_config) -> EMASchedule:
    """The policy's own schedule when its config sets `ema_power` > 0 (e.g. Diffusion Policy's
    recipe), else the run's constant `train.ema_decay` (0 = off)."""
    power = float(policy_config.ema_power or 0.0)
    if power > 0:
        return EMASchedule(power=power, inv_gamma=float(policy_config.ema_inv_gamma), max_decay=float(policy_config.ema_max_decay))
    return EMASchedule(decay=train_decay)


class WeightAverage:
    """Shadow copies of `parameters` updated as e <- d e + (1 - d) p after each optimizer step."""

    def __init__(self, parameters, schedule: EMASchedule):
        self.parameters = list(parameters)
        self.schedule = schedule
        self.shadow = [p.detach().clone() for p in self.parameters]

    @torch.no_grad()
    def update(self, step: int) -> None:
        """Fold the parameters into the average with the schedule's decay after optimizer step `step` (1-based)."""
        d = self.schedule.at(step)
        for e, p in zip(self.shadow, self.parameters):
            e.mul_(d).add_(p.detach(), alpha=1.0 - d)

    @torch.no_grad()
    def copy_to_parameters(self) -> None:
        """Overwrite the policy's parameters with the average (done once, before the model is saved)."""
        for e, p in zip(self.shadow, self.parameters):
            p.copy_(e)

    def state(self) -> dict[str, torch.Tensor]:
        """The average as contiguous tensors `p<i>`, for safetensors."""
        return {f"p{i}": t.contiguous() for i, t in enumerate(self.shadow)}

    @torch.no_grad()
    def load_state(self, saved: dict[str, torch.Tensor]) -> None:
        """Restore the average `state` wrote; an error when the parameter count differs."""
        if len(saved) != len(self.shadow):
            raise ValueError(f"ema state has {len(saved)} tensors, the policy {len(self.shadow)} parameters")
        for i, t in enumerate(self.shadow):
            t.copy_(saved[f"p{i}"])
