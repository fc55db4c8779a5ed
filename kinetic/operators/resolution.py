"""Quadrature sizes of the collision integral (a plain record, cheap to import)."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Resolution", "pair_kick"]


def pair_kick(alpha: float, mi: float, mj: float) -> float:
    """The restituting kick factor of the pair (i, j), ``(1 + 1/alpha) max(mu_ij, mu_ji)``
    (the largest velocity change of the inverse collision per unit relative velocity), which sets
    how strongly the gain integrand concentrates (operators.collision.pair_extra_points)."""
    return (1.0 + 1.0 / alpha) * max(mi, mj) / (mi + mj)


@dataclass(frozen=True)
class Resolution:
    """Quadrature sizes of the collision integral.

    ``strong``: an optional rule for the pairs whose kick factor (:func:`pair_kick`) exceeds
    ``strong_kick`` (strongly inelastic or very unequal pairs, where a rule that suffices for the
    others is too coarse); None: one rule for every pair."""

    partner: int = 4        # partner-speed Gauss-Legendre points per panel of one thermal speed
    partner_range: float = 7.0   # partner speeds up to this many thermal speeds
    angles: int = 24        # relative-angle points (periodised shifted lattice in theta)
    impact: int = 4         # Gauss-Legendre points per impact piece (2 pieces, 2 sides in 2D)
    azimuths: int = 8       # impact azimuths (3D only)
    strong: Resolution | None = None
    strong_kick: float = 2.0

    def for_kick(self, kick: float) -> "Resolution":
        """The rule of a pair with kick factor ``kick``: ``strong`` above ``strong_kick``."""
        if self.strong is not None and kick > self.strong_kick:
            return self.strong
        return self
