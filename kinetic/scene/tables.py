"""The leaf tables of a scene: one species, and the heat bath."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Species", "Bath"]


@dataclass(frozen=True)
class Species:
    """One species: mass ``m_i``, diameter ``s_i``, absolute number density ``n_i`` (reduced units)."""

    name: str
    mass: float
    diameter: float
    density: float
    number: int | None = None                 # spatial scenes: simulated particle count
    force: tuple[float, ...] | None = None    # constant force F_i (one entry per axis)


@dataclass(frozen=True)
class Bath:
    """Heat bath (docs/physics.md#heat-bath).

    recipe: "1" (friction gamma/m_i), "2" (friction beta), "white_noise" or "none".
    rate: gamma (recipe 1) or beta (recipe 2), 1/time; 0.0 otherwise.
    temperature: T_b (for white noise / none: the reference temperature, default 1).
    noise: white noise only, ``xi_i^2`` per species (velocity^2 / time).
    axis_temperatures: bath temperature per axis (``[bath] temperature = [T_x, T_y]``); then
    ``temperature`` is their mean, the isotropic equivalent.
    """

    recipe: str
    rate: float
    temperature: float
    noise: tuple[float, ...] | None = None
    axis_temperatures: tuple[float, ...] | None = None   # T_b per axis (anisotropic bath)

    @property
    def driven(self) -> bool:
        """A bath that feeds energy (every recipe but "none")."""
        return self.recipe != "none"

    @property
    def has_friction(self) -> bool:
        """Recipes 1 and 2: friction and noise (an Ornstein-Uhlenbeck bath)."""
        return self.recipe in ("1", "2")

    @property
    def white_noise(self) -> bool:
        """White noise: diffusion without friction."""
        return self.recipe == "white_noise"
