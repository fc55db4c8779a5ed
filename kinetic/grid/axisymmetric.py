"""Axisymmetric velocity grid of one species in d = 3 (one distinguished axis, z).

f_i(v) = f_i(v_par, v_perp) with v_par = v_z, v_perp = (v_x^2 + v_y^2)^(1/2), even in v_perp.
Nodes (z_a, r_b) = (c + (a + 1/2 - N/2) h_z, (b + 1/2) h_r), a = 0..N-1, b = 0..M-1: centred at
the species' drift c along the axis, cell centres in v_perp (no node on the axis), scaled per
direction to the thermal speeds, h_z = 2 c_max v_par,th / N, h_r = c_max v_perp,th / M.

Weights W_ab = h_z w_b with w_b the rule for int_0^inf 2 pi r F(r) dr: the midpoint rule 2 pi h r_b
(spectrally accurate in z, but only second order in r: the integrand r F(r) of an even F is odd,
and the Euler-Maclaurin terms at r = 0 do not vanish) plus the Euler-Maclaurin end corrections

    int_0^inf g dr = h sum_b g(r_b) + sum_k h^2k B_2k(1/2) / (2k)! g^(2k-1)(0),   g = r F,

with g^(2k-1)(0) = (2k-1)! c_(k-1) from the even polynomial F ~ sum_k c_k r^2k through the first
``AXIS_ORDER`` nodes: a correction of the first four weights, error O(h^10) (measured: relative
5e-8 at h = 0.28 thermal widths against 5e-3 for the plain midpoint rule).

ln f between nodes: the interpolant of ``kernels.axisymmetric`` (tensor cubic Lagrange, mirror
nodes across the axis, quadratic extrapolation beyond the grid).
"""
from dataclasses import dataclass
from functools import cached_property
from math import factorial

import numpy as np

from ..kernels.axisymmetric import interp_log_axi

#: even-polynomial order of the axis correction of the radial weights
AXIS_ORDER = 4
_B_HALF = {1: -1.0 / 12.0, 2: 7.0 / 240.0, 3: -31.0 / 1344.0, 4: 127.0 / 3840.0,
           5: -2555.0 / 33792.0}


def radial_weights(M: int, h: float, order: int = AXIS_ORDER) -> np.ndarray:
    """Weights w_b with sum_b w_b F(r_b) ~ int_0^inf 2 pi r F(r) dr at r_b = (b + 1/2) h for
    smooth even F decayed at the end (module docstring)."""
    r = (np.arange(M) + 0.5) * h
    w = h * r.copy()
    K = min(order, M)
    V = r[:K, None] ** (2 * np.arange(K))[None, :]
    e = np.array([h ** (2 * k + 2) * _B_HALF[k + 1] / factorial(2 * k + 2) * factorial(2 * k + 1)
                  for k in range(K)])
    w[:K] += np.linalg.solve(V.T, e)
    return 2.0 * np.pi * w


@dataclass(frozen=True)
class AxisymmetricGrid:
    """``points`` nodes along the axis x ``perp_points`` in v_perp; ``centre``: the drift
    along the axis; ``thermal_speed``: (parallel, perpendicular)."""

    points: int
    centre: float
    thermal_speed: tuple
    c_max: float
    perp_points: int = 0          # 0: the same as ``points``

    def __post_init__(self):
        if self.points < 8 or self.shape[1] < 8:
            raise ValueError(f"grid points = {self.shape}: need at least 8 per direction")
        if len(self.thermal_speed) != 2 or min(self.thermal_speed) <= 0 or self.c_max <= 0:
            raise ValueError("thermal_speed needs 2 components > 0 and c_max must be > 0")

    dim = 3

    @property
    def shape(self) -> tuple:
        return (int(self.points), int(self.perp_points or self.points))

    @cached_property
    def h(self) -> np.ndarray:
        return np.array([2.0 * self.c_max * self.thermal_speed[0] / self.shape[0],
                         self.c_max * self.thermal_speed[1] / self.shape[1]])

    @cached_property
    def axes(self) -> tuple:
        """Node coordinates along the axis (z) and in v_perp (r)."""
        N, M = self.shape
        z = self.centre + (np.arange(N) + 0.5 - 0.5 * N) * self.h[0]
        r = (np.arange(M) + 0.5) * self.h[1]
        return z, r

    @cached_property
    def geometry(self) -> np.ndarray:
        """(z0, r0, hz, hr) for the kernels."""
        z, r = self.axes
        return np.array([z[0], r[0], self.h[0], self.h[1]])

    @cached_property
    def mesh(self) -> tuple:
        z, r = self.axes
        return np.meshgrid(z, r, indexing="ij")

    @cached_property
    def weight(self) -> np.ndarray:
        """Node weights (N, M): h_z times the radial weights (2 pi r included)."""
        return self.h[0] * np.broadcast_to(radial_weights(self.shape[1], self.h[1]),
                                           self.shape).copy()

    def mass(self, f: np.ndarray) -> float:
        """Number density sum_ab W_ab f_ab of nodal values ``f``."""
        return (self.weight * f).sum()

    @staticmethod
    def cap(u: np.ndarray) -> float:
        """Cap of the extrapolated ln f: one e-fold above the largest value on the grid's outer
        boundary (both ends in z, the outer end in r; the axis is no boundary)."""
        return float(max(u[0].max(), u[-1].max(), u[:, -1].max())) + 1.0

    def log_f(self, u: np.ndarray, z, r) -> np.ndarray:
        """ln f of the interpolant at points (z, r) (arrays of one shape; r >= 0)."""
        z = np.asarray(z, float)
        r = np.broadcast_to(np.asarray(r, float), z.shape)
        out = np.empty(z.size)
        interp_log_axi(np.ascontiguousarray(u, float), *self.geometry, self.cap(u),
                       np.ascontiguousarray(z.ravel()), np.ascontiguousarray(r.ravel()), out)
        return out.reshape(z.shape)

    def maxwellian_log(self, density: float, mass: float, temperature, drift: float = 0.0):
        """Nodal ln f of the drifting Maxwellian with T_par, T_perp:
        n (m/2 pi T_par)^(1/2) (m/2 pi T_perp) exp(-m (v_z - u)^2/2 T_par - m v_perp^2/2 T_perp)."""
        T = np.broadcast_to(np.asarray(temperature, float), (2,))
        Z, R = self.mesh
        return (np.log(density) + 0.5 * np.log(mass / (2 * np.pi * T[0]))
                + np.log(mass / (2 * np.pi * T[1]))
                - mass * (Z - drift) ** 2 / (2 * T[0]) - mass * R ** 2 / (2 * T[1]))

    def moments(self, u: np.ndarray, mass: float) -> dict:
        """Density, drift (u_par, 0), temperatures (T_par, T_perp) with T_par = m <(v_z - u)^2>,
        T_perp = m <v_perp^2> / 2, T = (T_par + 2 T_perp) / 3, a2 and a3 with
        c = |v - u| / sqrt(2 T / m) (docs/physics.md#observables, d = 3)."""
        f = np.exp(u)
        W = self.weight
        Z, R = self.mesh
        n = (W * f).sum()
        uz = (W * f * Z).sum() / n
        dz = Z - uz
        Tz = mass * (W * f * dz * dz).sum() / n
        Tr = 0.5 * mass * (W * f * R * R).sum() / n
        T = (Tz + 2.0 * Tr) / 3.0
        c2 = (dz * dz + R * R) * mass / (2.0 * T)
        c4 = (W * f * c2 * c2).sum() / n / 3.75            # <c^4>_M = d(d+2)/4 = 15/4
        c6 = (W * f * c2 ** 3).sum() / n / 13.125          # <c^6>_M = d(d+2)(d+4)/8
        return {"density": float(n), "drift": np.array([uz, 0.0]),
                "temperature_axis": np.array([Tz, Tr]), "temperature": float(T),
                "a2": float(c4 - 1.0), "a3": float(-c6 + 3.0 * c4 - 2.0)}

    def _inside(self, z, r):
        """Points inside the grid's outer cell faces (|z - centre| <= N h_z / 2, r <= M h_r)."""
        return (np.abs(z - self.centre) <= 0.5 * self.shape[0] * self.h[0]) & \
            (r <= self.shape[1] * self.h[1])

    def _f(self, u, z, r):
        """The interpolant's f at (z, r), zero outside the grid."""
        return np.where(self._inside(z, r), np.exp(self.log_f(u, z, r)), 0.0)

    @staticmethod
    def _bin_nodes(edges, gauss_points):
        """Gauss-Legendre nodes (bins, gauss) in every bin and the weights that average."""
        gx, gw = np.polynomial.legendre.leggauss(int(gauss_points))
        lo, width = edges[:-1], np.diff(edges)
        return lo[:, None] + 0.5 * width[:, None] * (gx[None, :] + 1.0), 0.5 * gw

    def component_pdfs(self, u, mass, mom, edges, gauss_points=4, transverse=48):
        """Bin-averaged marginal pdfs of (v_z - u) / sqrt(T_par / m) and of one perpendicular
        component v_x / sqrt(T_perp / m) (each scaled by its own temperature; zero beyond the
        grid's outer faces), averaged over every bin by ``gauss_points``-point Gauss-Legendre.
        Parallel: int f 2 pi r dr by the grid's radial weights. Perpendicular: int f dz dv_y by
        the nodes' rule in z and ``transverse``-point Gauss-Legendre in v_y up to the grid's
        end. (Exact for a bi-Maxwellian to ~1e-9; the earlier sub-sampled histograms aliased
        by about 1 %.)"""
        T = mom["temperature_axis"]
        z_nodes, r_nodes = self.axes
        n = float((self.weight * np.exp(u)).sum())
        x, w = self._bin_nodes(edges, gauss_points)
        # parallel: sum_b w_b f(z, r_b)
        unit = np.sqrt(T[0] / mass)
        zq = (mom["drift"][0] + unit * x).ravel()
        Z, R = np.meshgrid(zq, r_nodes, indexing="ij")
        wr = radial_weights(self.shape[1], self.h[1])
        pz = (self._f(u, Z, R) @ wr) * unit / n
        # perpendicular: 2 int_0^Y dv_y h_z sum_a f(z_a, sqrt(v_x^2 + v_y^2))
        unit = np.sqrt(T[1] / mass)
        vx = np.abs(unit * x).ravel()
        top = np.sqrt(np.maximum((self.shape[1] * self.h[1]) ** 2 - vx ** 2, 0.0))
        gy, gwy = np.polynomial.legendre.leggauss(int(transverse))
        vy = 0.5 * top[:, None] * (gy[None, :] + 1.0)                      # (q, t)
        rr = np.sqrt(vx[:, None] ** 2 + vy ** 2)
        F = self._f(u, np.broadcast_to(z_nodes[None, None, :], rr.shape + (z_nodes.size,)),
                    np.broadcast_to(rr[..., None], rr.shape + (z_nodes.size,)))
        px = 2.0 * (0.5 * top) * (F.sum(axis=2) * self.h[0] @ gwy) * unit / n
        return tuple((p.reshape(x.shape) * w[None, :]).sum(axis=1) for p in (pz, px))

    def speed_pdf(self, u, mass, mom, edges, gauss_points=4, polar=32):
        """Bin-averaged pdf of the reduced speed c = |v - u| / sqrt(2 T / m): f integrated
        over the sphere of radius c about the drift (``polar``-point Gauss-Legendre in
        cos theta, the azimuth by symmetry), zero outside the grid, averaged over every bin by
        ``gauss_points``-point Gauss-Legendre."""
        unit = np.sqrt(2 * mom["temperature"] / mass)
        x, w = self._bin_nodes(edges, gauss_points)
        c = x.ravel()
        mu, wmu = np.polynomial.legendre.leggauss(int(polar))
        Z = mom["drift"][0] + unit * c[:, None] * mu[None, :]
        R = unit * c[:, None] * np.sqrt(1.0 - mu * mu)[None, :]
        n = float((self.weight * np.exp(u)).sum())
        p = 2.0 * np.pi * (unit * c) ** 2 * (self._f(u, Z, R) @ wmu) * unit / n
        return (p.reshape(x.shape) * w[None, :]).sum(axis=1)
