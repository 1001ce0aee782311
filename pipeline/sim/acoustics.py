"""Free-free (Euler-Bernoulli) bar acoustics of the chime tubes.

f_n = (beta_n L)^2 / (2 pi L^2) * sqrt(E I / (rho A)); for a thin tube I/A = (r_o^2 + r_i^2) / 4.
So f ∝ 1/L^2 (the bar law) and the partials stand at 1 : 2.757 : 5.404 : 8.933 : 13.344.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.sim.config import TubeMaterial

# Roots of cos(x) cosh(x) = 1 (free-free beam), x = beta_n L.
FREE_FREE_BETA_L = (4.730040745, 7.853204624, 10.99560784, 14.13716549, 17.27875966)
FUNDAMENTAL_NODE_FRACTION = 0.2242  # first-mode node, fraction of L from either end


def _stiffness_factor(material: TubeMaterial) -> float:
    """sqrt(E I / (rho A)) in m^2/s for a tube."""
    r_o = material.outer_radius_m
    r_i = r_o - material.wall_m
    radius_of_gyration = math.sqrt(r_o**2 + r_i**2) / 2.0
    return math.sqrt(material.youngs_modulus_pa / material.density_kg_m3) * radius_of_gyration


def fundamental_hz(length_m: float, material: TubeMaterial) -> float:
    """First free-free mode frequency (Hz) of a tube of `length_m`."""
    return FREE_FREE_BETA_L[0] ** 2 / (2.0 * math.pi * length_m**2) * _stiffness_factor(material)


def tube_length_m(frequency_hz: float, material: TubeMaterial) -> float:
    """Length (m) whose first free-free mode sounds `frequency_hz` (inverse of `fundamental_hz`)."""
    if frequency_hz <= 0:
        raise ValueError(f"frequency_hz must be positive, got {frequency_hz}")
    return math.sqrt(FREE_FREE_BETA_L[0] ** 2 / (2.0 * math.pi * frequency_hz) * _stiffness_factor(material))


def partial_ratios(n: int) -> np.ndarray:
    """(beta_n L / beta_1 L)^2 for the first n modes: 1, 2.7565, 5.4039, 8.9330, 13.3443."""
    b = np.asarray(FREE_FREE_BETA_L[:n])
    return (b / b[0]) ** 2


def mode_shape(mode: int, position_fraction: float | np.ndarray) -> np.ndarray:
    """Normalised free-free mode shape phi_mode(x/L), |phi| = 2 at the free ends.

    `mode` is 0-based; `position_fraction` is the contact point along the tube, 0 = top end.
    """
    bl = FREE_FREE_BETA_L[mode]
    x = bl * np.clip(np.asarray(position_fraction, dtype=np.float64), 0.0, 1.0)
    sigma = (math.cosh(bl) - math.cos(bl)) / (math.sinh(bl) - math.sin(bl))
    return np.cosh(x) + np.cos(x) - sigma * (np.sinh(x) + np.sin(x))
