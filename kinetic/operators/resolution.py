"""Quadrature sizes of the collision integral (a plain record, cheap to import)."""
from dataclasses import dataclass

__all__ = ["Resolution"]


@dataclass(frozen=True)
class Resolution:
    """Quadrature sizes of the collision integral."""

    partner: int = 4        # partner-speed Gauss-Legendre points per panel of one thermal speed
    partner_range: float = 7.0   # partner speeds up to this many thermal speeds
    angles: int = 24        # relative-angle points (periodised shifted lattice in theta)
    impact: int = 4         # Gauss-Legendre points per impact piece (2 pieces, 2 sides in 2D)
    azimuths: int = 8       # impact azimuths (3D only)
