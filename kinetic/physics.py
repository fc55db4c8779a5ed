"""Physics shared by every method, written once: angular integrals, mean free time, bath coefficients.

Notation and sources: ``docs/physics.md`` (the model of Pagnani, Marini Bettolo Marconi and
Puglisi, Phys. Rev. E 66, 051304 (2002), with the corrected collision rule).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["angular_b", "mean_speed_factor", "mean_free_time", "bath_coefficients",
           "maxwellian_log", "RECIPES"]

#: bath recipes: "1" (friction gamma/m_i), "2" (friction beta), "white_noise", "none"
RECIPES = ("1", "2", "white_noise", "none")


def angular_b(k: int | float, d: int) -> float:
    """Angular integral ``B_k = int ds Theta(s.g)(s.g)^k = pi^((d-1)/2) G((k+1)/2) / G((k+d)/2)``.

    B_1 = 2 (2-D), pi (3-D); B_3 = 4/3 (2-D), pi/2 (3-D).  docs/physics.md#collision-integral.
    """
    return math.pi ** ((d - 1) / 2) * math.gamma((k + 1) / 2) / math.gamma((k + d) / 2)


def mean_speed_factor(d: int) -> float:
    """``Gamma((d+1)/2) / Gamma(d/2)``: ``<|g|> = sqrt(2 T (1/m_i + 1/m_j))`` times this factor
    for Maxwellians at a common temperature T."""
    return math.gamma((d + 1) / 2) / math.gamma(d / 2)


def mean_free_time(dim, masses, diameters, densities, temperature) -> float:
    """Mean free time at temperature ``T`` (reduced time units)::

        1/tau_c = sum_i x_i sum_j n_j sigma_ij^(d-1) B_1 <|g_ij|>,
        <|g_ij|> = sqrt(2 T (1/m_i + 1/m_j)) Gamma((d+1)/2) / Gamma(d/2).
    """
    masses, diameters, densities = (np.asarray(a, dtype=np.float64)
                                    for a in (masses, diameters, densities))
    sig = 0.5 * (diameters[:, None] + diameters[None, :])
    gbar = (np.sqrt(2.0 * temperature * (1.0 / masses[:, None] + 1.0 / masses[None, :]))
            * math.gamma((dim + 1) / 2) / math.gamma(dim / 2))
    x = densities / densities.sum()
    rate = float(np.sum(x[:, None] * densities[None, :] * sig ** (dim - 1)
                        * angular_b(1, dim) * gbar))
    return 1.0 / rate


def bath_coefficients(recipe: str, rate: float, temperature: float, masses,
                      noise=None) -> tuple[np.ndarray, np.ndarray]:
    """Friction ``beta_i`` (1/time) and diffusion ``D_i`` (velocity^2/time) of a bath recipe.

    recipe "1": beta_i = gamma/m_i; "2": beta_i = beta; both D_i = beta_i T_b / m_i;
    "white_noise": beta_i = 0, D_i = xi_i^2 / 2 (``noise`` holds xi_i^2); "none": both 0.
    docs/physics.md#heat-bath.
    """
    m = np.asarray(masses, dtype=np.float64)
    if recipe == "1":
        beta = rate / m
    elif recipe == "2":
        beta = np.full_like(m, rate)
    else:
        beta = np.zeros_like(m)
    if recipe == "white_noise":
        return beta, 0.5 * np.array(noise, dtype=np.float64)
    return beta, beta * temperature / m


def maxwellian_log(d: int, density, mass, temperature, v):
    """``ln f_M(v) = ln n + (d/2) ln(m / (2 pi T)) - m v^2 / (2 T)`` (velocity units of the
    scene; f per unit velocity volume).  docs/physics.md#observables."""
    return (np.log(density) + 0.5 * d * np.log(mass / (2 * np.pi * temperature))
            - mass * v ** 2 / (2.0 * temperature))
