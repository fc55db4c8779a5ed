"""Quadrature rules of the collision integral on radial grids.

The gain and loss terms at a node need integrals over the partner's speed, the angle between
the two velocities, and the impact direction. Each is a one-dimensional rule; their tensor
product is used by the kernels. Randomisation: the relative-angle lattice (d = 2) or the
impact azimuth lattice (d = 3) is shifted by a random fraction of its step, so independent
shifts give independent, unbiased realisations of the quadrature (a randomly shifted lattice
rule); the spread over shifts is the quadrature's error estimate.

Sources: Gauss-Legendre rules (numpy); angular integrals
B_k from docs/physics.md#collision-integral.
"""
import functools
from dataclasses import dataclass

import numpy as np

from ..grid.radial import sphere_area
from ..physics import angular_b


@dataclass(frozen=True)
class PartnerRule:
    """Speeds ``w`` and weights ``W`` with int d^d w F(|w|) ~ sum_q W_q F(w_q): composite
    Gauss-Legendre panels (``panels``), robust for any tail shape."""

    w: np.ndarray
    W: np.ndarray

    @classmethod
    def panels(cls, dim: int, scale: float, c_end: float, per_panel: int = 4,
               width: float = 1.0, split=None) -> "PartnerRule":
        """Composite Gauss-Legendre on panels of ``width`` thermal speeds ``scale`` up to
        ``c_end`` (robust for any tail shape).

        With ``split`` (an array of speeds v_a), one rule per v_a whose panels are also broken at
        w = v_a, where the angle-averaged integrand is not smooth (the cone point of |v - w|);
        every row has the same number of points. Returns ``w`` and ``W`` of shape (len(split), M)
        in that case, else (M,).
        """
        edges = np.arange(0.0, c_end + 1e-12, width) * scale
        if edges[-1] < c_end * scale:
            edges = np.append(edges, c_end * scale)
        x, wg = _gauss_legendre(per_panel)

        def rule(e):
            # e: panel edges, (n_edges,) or one row of edges per rule (rows, n_edges)
            lo, hi = e[..., :-1, None], e[..., 1:, None]
            shape = e.shape[:-1] + (-1,)
            w = (lo + 0.5 * (hi - lo) * (x + 1.0)).reshape(shape)
            W = (0.5 * (hi - lo) * wg).reshape(shape) * sphere_area(dim) * w ** (dim - 1)
            return w, W

        if split is None:
            w, W = rule(edges)
            return cls(w=w, W=W)
        v = np.asarray(split, float)
        inside = ((edges[0] < v) & (v < edges[-1])
                  & (np.abs(edges[None, :] - v[:, None]).min(axis=1) > 1e-9 * scale))
        k = len(edges) - 2
        extra = np.where(inside, v, 0.5 * (edges[k] + edges[k + 1]))
        rows = np.sort(np.concatenate([np.broadcast_to(edges, (v.size, edges.size)),
                                       extra[:, None]], axis=1), axis=1)
        w, W = rule(rows)
        return cls(w=w, W=W)


@functools.lru_cache(maxsize=None)
def _gauss_legendre(n: int):
    """Gauss-Legendre nodes and weights on [-1, 1] (read-only arrays, computed once per n)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


@dataclass(frozen=True)
class AngleRule:
    """Directions of w relative to v over the half range theta in [0, pi]: cos, sin and weights
    summing to 1 (a direction average; the other half is the mirror image, which the symmetric
    impact rule covers).

    theta = pi psi(tau) with the periodising map psi(tau) = tau - sin(2 pi tau) / (2 pi) and a
    randomly shifted lattice tau_k = (k + shift) / M. The map's derivative vanishes at both ends,
    so the transformed integrand is smooth and periodic even when |v - w| has its cone point at
    theta = 0 (v = w), and the shifted trapezoid rule converges fast; each shift in [0, 1) gives
    an unbiased realisation. d = 3 adds the measure sin(theta) / 2.
    """

    cos: np.ndarray
    sin: np.ndarray
    W: np.ndarray

    @classmethod
    def build(cls, dim: int, points: int, shift: float = 0.5) -> "AngleRule":
        tau = (np.arange(points) + shift) / points
        th = np.pi * (tau - np.sin(2.0 * np.pi * tau) / (2.0 * np.pi))
        wt = (1.0 - np.cos(2.0 * np.pi * tau)) / points
        if dim == 3:
            wt = wt * 0.5 * np.pi * np.sin(th)
        return cls(np.cos(th), np.sin(th), wt / wt.sum())


@dataclass(frozen=True)
class ImpactRule:
    """Impact vectors s = sx ghat + sy e1 + sz e2 (s.ghat = sx > 0) and weights with the factor
    (s.ghat) included, normalised to sum to B_1.

    The range of s.ghat is split at ``x_c``: below it (grazing impacts) lie the only impacts whose
    restituting velocities stay in the bulk when the kick factor (1 + 1/alpha) mu is large, so
    both pieces get their own Gauss-Legendre rule. d = 2: rule in the impact angle phi on both
    sides of ghat. d = 3: rule in x = s.ghat and a shifted lattice in the azimuth.
    """

    sx: np.ndarray
    sy: np.ndarray
    sz: np.ndarray
    W: np.ndarray

    @classmethod
    def build(cls, dim: int, points: int, kick: float, azimuths: int = 8,
              shift: float = 0.5) -> "ImpactRule":
        x_c = min(0.5, 2.0 / max(kick, 1e-12))
        xg, wg = np.polynomial.legendre.leggauss(points)
        if dim == 2:
            phi_c = np.arccos(x_c)
            phis, wts = [], []
            for lo, hi in ((0.0, phi_c), (phi_c, 0.5 * np.pi)):
                phis.append(lo + 0.5 * (hi - lo) * (xg + 1.0))
                wts.append(0.5 * (hi - lo) * wg)
            phi = np.concatenate(phis)
            wt = np.concatenate(wts) * np.cos(phi)
            phi = np.concatenate([phi, -phi])
            wt = np.concatenate([wt, wt])
            sx, sy, sz = np.cos(phi), np.sin(phi), np.zeros_like(phi)
        else:
            xs, wts = [], []
            for lo, hi in ((0.0, x_c), (x_c, 1.0)):
                xs.append(lo + 0.5 * (hi - lo) * (xg + 1.0))
                wts.append(0.5 * (hi - lo) * wg)
            x = np.concatenate(xs)
            wx = np.concatenate(wts) * x
            psi = 2.0 * np.pi * (np.arange(azimuths) + shift) / azimuths
            X, P = np.meshgrid(x, psi, indexing="ij")
            WX = np.repeat(wx[:, None], azimuths, axis=1) * (2.0 * np.pi / azimuths)
            r = np.sqrt(1.0 - X ** 2)
            sx, sy, sz, wt = X.ravel(), (r * np.cos(P)).ravel(), (r * np.sin(P)).ravel(), WX.ravel()
        wt = wt * angular_b(1, dim) / wt.sum()
        return cls(sx, sy, sz, wt)
