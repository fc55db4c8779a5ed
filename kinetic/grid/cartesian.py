"""Uniform Cartesian velocity grid of one species in d = 2 (anisotropic homogeneous scenes).

Nodes v_ab = (c_x + (a + 1/2 - N/2) h_x, c_y + (b + 1/2 - N/2) h_y), a, b = 0..N-1: the grid of
species i is centred at its drift velocity c = u_i and scaled per axis to its thermal speeds,
h_k = 2 c_max sqrt(2 theta_k / m_i) / N, so it spans c_max thermal speeds on each side of the
drift (theta_k a scale temperature per axis, usually the expected T_i,k).

Moments use the nodal values with the weight h_x h_y (the midpoint rule: spectrally accurate for
a smooth f that has decayed to round-off at the grid's edge). The same weight defines the discrete
number density that the operators conserve. ln f between nodes: the interpolant of
``kernels.cartesian`` (tensor cubic Lagrange, quadratic extrapolation beyond the grid, bounded
one e-fold above the nearest point of the grid).
"""
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..kernels.cartesian import interp_log2


@dataclass(frozen=True)
class CartesianGrid:
    """``points`` x ``points`` nodes, centre ``centre`` (velocity), thermal speed per axis."""

    points: int
    centre: tuple
    thermal_speed: tuple
    c_max: float

    def __post_init__(self):
        if self.points < 8:
            raise ValueError(f"grid points = {self.points}: need at least 8 per axis")
        if len(self.centre) != 2 or len(self.thermal_speed) != 2:
            raise ValueError("CartesianGrid is two-dimensional: centre and thermal_speed need 2 "
                             "components")
        if min(self.thermal_speed) <= 0 or self.c_max <= 0:
            raise ValueError("thermal_speed and c_max must be > 0")

    dim = 2

    @cached_property
    def h(self) -> np.ndarray:
        return 2.0 * self.c_max * np.asarray(self.thermal_speed, float) / self.points

    @cached_property
    def axes(self) -> tuple:
        """Node coordinates along x and y (1-D arrays)."""
        k = np.arange(self.points) + 0.5 - 0.5 * self.points
        return tuple(self.centre[i] + k * self.h[i] for i in range(2))

    @cached_property
    def geometry(self) -> np.ndarray:
        """(x0, y0, hx, hy) for the kernels."""
        x, y = self.axes
        return np.array([x[0], y[0], self.h[0], self.h[1]])

    @cached_property
    def mesh(self) -> tuple:
        x, y = self.axes
        return np.meshgrid(x, y, indexing="ij")

    @property
    def weight(self) -> float:
        """Cell area h_x h_y: the weight of every node in moments and the mass."""
        return float(self.h[0] * self.h[1])

    @property
    def shape(self) -> tuple:
        """Nodes per axis (x, y)."""
        return (int(self.points), int(self.points))

    def mass(self, f: np.ndarray) -> float:
        """Number density sum_ab W f_ab of nodal values ``f``."""
        return self.weight * f.sum()

    @staticmethod
    def cap(u: np.ndarray) -> float:
        """Scalar cap of the extrapolated ln f: one e-fold above the largest value on the
        boundary ring (never reached by a decaying quadratic, so Maxwellians stay exact). The
        kernels also bound the extrapolation locally, one e-fold above the interpolant at the
        nearest point of the grid (``kernels.cartesian.LOCAL_MARGIN``); this cap only matters
        where a subclass lowers it (``anisotropic_relax.RelaxGrid``)."""
        return float(max(u[0].max(), u[-1].max(), u[:, 0].max(), u[:, -1].max())) + 1.0

    def log_f(self, u: np.ndarray, x, y) -> np.ndarray:
        """ln f of the interpolant at points (x, y) (arrays of one shape)."""
        x = np.asarray(x, float)
        y = np.broadcast_to(np.asarray(y, float), x.shape)
        out = np.empty(x.size)
        interp_log2(np.ascontiguousarray(u, float), *self.geometry, self.cap(u),
                    np.ascontiguousarray(x.ravel()), np.ascontiguousarray(y.ravel()), out)
        return out.reshape(x.shape)

    def maxwellian_log(self, density: float, mass: float, temperature, drift=(0.0, 0.0)):
        """Nodal ln f of the drifting Maxwellian with temperature T_k per axis:
        n prod_k (m / 2 pi T_k)^(1/2) exp(-m (v_k - u_k)^2 / 2 T_k)."""
        T = np.broadcast_to(np.asarray(temperature, float), (2,))
        X, Y = self.mesh
        return (np.log(density) + 0.5 * np.log(mass / (2 * np.pi * T[0]))
                + 0.5 * np.log(mass / (2 * np.pi * T[1]))
                - mass * (X - drift[0]) ** 2 / (2 * T[0]) - mass * (Y - drift[1]) ** 2 / (2 * T[1]))

    def moments(self, u: np.ndarray, mass: float) -> dict:
        """Density, drift u_k, temperatures T_k = m <(v_k - u_k)^2>, T = mean over axes,
        a2 = <c^4>/<c^4>_M - 1 and a3 with c = |v - u| / sqrt(2 T / m) (docs/physics.md#observables)."""
        f = np.exp(u)
        W = self.weight
        X, Y = self.mesh
        n = W * f.sum()
        ux = W * (f * X).sum() / n
        uy = W * (f * Y).sum() / n
        dx, dy = X - ux, Y - uy
        Tx = mass * W * (f * dx * dx).sum() / n
        Ty = mass * W * (f * dy * dy).sum() / n
        T = 0.5 * (Tx + Ty)
        c2 = (dx * dx + dy * dy) * mass / (2.0 * T)
        c4 = W * (f * c2 * c2).sum() / n / 2.0           # <c^4>_M = d(d+2)/4 = 2
        c6 = W * (f * c2 ** 3).sum() / n / 6.0           # <c^6>_M = d(d+2)(d+4)/8 = 6
        return {"density": float(n), "drift": np.array([ux, uy]),
                "temperature_axis": np.array([Tx, Ty]), "temperature": float(T),
                "a2": float(c4 - 1.0), "a3": float(-c6 + 3.0 * c4 - 2.0)}

    def _subsample(self, u, sx, sy):
        """The interpolant at sx x sy midpoints of every cell: (X, Y, normalised weights)."""
        x, y = self.axes
        pts = []
        for c, h, sub in ((x, self.h[0], sx), (y, self.h[1], sy)):
            off = (np.arange(sub) + 0.5) / sub - 0.5
            pts.append((c[:, None] + off[None, :] * h).ravel())
        XS, YS = np.meshgrid(*pts, indexing="ij")
        w = np.exp(self.log_f(u, XS, YS))
        return XS, YS, w / w.sum()

    @staticmethod
    def _sub(h, unit, edges, per_bin):
        """Sub-samples per cell so that about ``per_bin`` fall into every bin along an axis."""
        return int(max(4, np.ceil(per_bin * h / (unit * np.diff(edges).min()))))

    def component_pdfs(self, u, mass, mom, edges, gauss_points=4):
        """Bin-averaged marginal pdfs of z = (v_k - u_k) / sqrt(T_k / m) for k = x, y (each axis
        scaled by its own temperature; ``mom`` from :meth:`moments`).

        The marginal of the interpolant, p_k(v_k) = int f dv_l / n, is taken with the nodes'
        rule along the other axis l (on a node line the tensor interpolant is the 1-D one along
        k, and the rule is the one that defines n) and averaged over every bin by
        ``gauss_points``-point Gauss-Legendre, zero beyond the grid's outer cell faces.  (A
        histogram of an evenly spaced sub-sampling, the earlier method, aliases: its bins hold
        n or n + 1 samples, a relative error of about 1/n, 1.6 % at the centre of a Maxwellian
        with 32 samples per bin; this one is exact for a Maxwellian to ~1e-12.)"""
        T = mom["temperature_axis"]
        gx, gw = np.polynomial.legendre.leggauss(int(gauss_points))
        lo, width = edges[:-1], np.diff(edges)
        z = lo[:, None] + 0.5 * width[:, None] * (gx[None, :] + 1.0)       # (bins, gauss)
        ax = self.axes
        out = []
        for k in range(2):
            unit = np.sqrt(T[k] / mass)
            vk = (mom["drift"][k] + unit * z).ravel()
            other = ax[1 - k]
            V, O = np.meshgrid(vk, other, indexing="ij")
            xy = (V, O) if k == 0 else (O, V)
            f = np.exp(self.log_f(u, *xy))
            inside = np.abs(vk - self.centre[k]) <= 0.5 * self.points * self.h[k]
            marg = np.where(inside, f.sum(axis=1) * self.h[1 - k], 0.0)
            n = self.weight * np.exp(u).sum()
            p = (unit * marg / n).reshape(z.shape)
            out.append(0.5 * (p * gw[None, :]).sum(axis=1))
        return tuple(out)

    def speed_pdf(self, u, mass, mom, edges, gauss_points=4, angles=64):
        """Bin-averaged pdf of the reduced speed c = |v - u| / sqrt(2 T / m): the interpolant
        integrated over the circle of radius c about the drift (``angles`` equally spaced
        directions, the trapezoidal rule: spectrally accurate for a periodic integrand), zero
        outside the grid's outer cell faces, averaged over every bin by ``gauss_points``-point
        Gauss-Legendre (exact for a Maxwellian to ~1e-12; the earlier sub-sampled histogram
        aliased by about 1 %)."""
        unit = np.sqrt(2 * mom["temperature"] / mass)
        gx, gw = np.polynomial.legendre.leggauss(int(gauss_points))
        lo, width = edges[:-1], np.diff(edges)
        c = (lo[:, None] + 0.5 * width[:, None] * (gx[None, :] + 1.0)).ravel()
        phi = 2.0 * np.pi * np.arange(int(angles)) / int(angles)
        X = mom["drift"][0] + unit * c[:, None] * np.cos(phi)[None, :]
        Y = mom["drift"][1] + unit * c[:, None] * np.sin(phi)[None, :]
        half = 0.5 * self.points * self.h
        inside = (np.abs(X - self.centre[0]) <= half[0]) & (np.abs(Y - self.centre[1]) <= half[1])
        f = np.where(inside, np.exp(self.log_f(u, X, Y)), 0.0)
        n = self.weight * np.exp(u).sum()
        p = (2.0 * np.pi * unit * unit * c * f.mean(axis=1) / n).reshape(lo.size, gx.size)
        return 0.5 * (p * gw[None, :]).sum(axis=1)
