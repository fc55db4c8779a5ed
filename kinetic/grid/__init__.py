"""Velocity grids of the kinetic solver."""
from .radial import RadialGrid

__all__ = ["RadialGrid"]
