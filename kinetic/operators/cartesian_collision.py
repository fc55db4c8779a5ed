"""Discrete Boltzmann collision operator of a mixture on per-species Cartesian grids (d = 2).

For every ordered species pair (i, j),

    J_ij(v_a) = G~_ij(v_a) - nu_ij(v_a) f_i(v_a),

with the strong-form gain G_ij of ``kernels.cartesian.gain_loss_pair`` (restituting velocities,
ln f interpolated there) and the loss frequency nu_ij on exactly the same quadrature samples, so
that for elastic collisions and a common (drifting) Maxwellian gain and loss cancel sample by
sample: the elastic Maxwellian is an exact discrete fixed point (the radial operator's design,
``operators.collision``, carried to two velocity components).

Quadrature (one family with the radial grids, ``operators.quadrature``): the partner velocity
in polar coordinates around the partner's drift, radius on Gauss-Legendre panels of one thermal
speed broken at |v - u_j| (the cone point of |g|), direction relative to v - u_j on a randomly
shiftable lattice after the periodising map theta = 2 pi tau - sin(2 pi tau) (fast convergence
even at the cone point), impact angle by ``ImpactRule`` (Gauss-Legendre split at grazing
impacts).

Exact mass and momentum per pair (the correction): the raw gain is multiplied by a linear
function of the velocity,

    G~_ij(v) = G_ij(v) (c0 + c1 xi + c2 eta),  xi, eta = (v - centre_i) / thermal speed_i per axis,

with (c0, c1, c2) solved from three conditions on the grid sums (weight W = h_x h_y):
sum W J_ij = 0 (mass of species i in every pair), and sum W m_i v J_ij = P_ij with
P_ij = (M_ij - M_ji) / 2, M_ij the momentum change of the uncorrected pair term (P_ii = 0).
So sum W m_i v J_ij + sum W m_j v J_ji = 0 exactly, collisions conserve total momentum to
round-off, and at the elastic Maxwellian (where M = 0 and gain = loss) c = (1, 0, 0): the fixed
point stays exact. |c0 - 1|, |c1|, |c2| are the gain quadrature's mass and momentum errors
(``corrections``, a diagnostic). Energy is not corrected; it is checked by the exact identities
(``anisotropic.balance_residuals``).
"""
from dataclasses import dataclass

import numpy as np

from ..kernels.cartesian import gain_loss_pair
from .collision import pair_extra_points
from ..physics import angular_b
from .quadrature import ImpactRule


@dataclass(frozen=True)
class CartesianResolution:
    """Quadrature sizes of the collision integral on Cartesian grids."""

    partner: int = 4          # Gauss-Legendre points per radial panel
    panel_width: float = 1.0  # panel width in the partner's thermal speeds
    partner_range: float = 6.0  # partner radius up to this many thermal speeds
    angles: int = 16          # direction lattice (full circle, periodised)
    impact: int = 3           # Gauss-Legendre points per impact piece (2 pieces, 2 sides)

    def __post_init__(self):
        for name in ("partner", "angles", "impact"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} = {getattr(self, name)}: need at least 1")
        if self.panel_width <= 0 or self.partner_range <= 0:
            raise ValueError("panel_width and partner_range must be > 0")

    def samples(self) -> int:
        """Gain samples per node and pair (with the split panel)."""
        panels = int(np.ceil(self.partner_range / self.panel_width)) + 1
        return panels * self.partner * self.angles * 4 * self.impact


def direction_rule(points: int, shift: float = 0.5):
    """Full-circle lattice after the periodising map: theta_k = 2 pi tau_k - sin(2 pi tau_k),
    tau_k = (k + shift)/M, weights 2 pi (1 - cos 2 pi tau_k)/M (sum 2 pi). The map's derivative
    vanishes at theta = 0, the direction of the cone point."""
    tau = (np.arange(points) + shift) / points
    th = 2.0 * np.pi * tau - np.sin(2.0 * np.pi * tau)
    w = 2.0 * np.pi * (1.0 - np.cos(2.0 * np.pi * tau)) / points
    return np.cos(th), np.sin(th), w * (2.0 * np.pi / w.sum())


class _Pair:
    def __init__(self, i, j, scene, grids, res: CartesianResolution, shift: float):
        alpha = float(scene.restitution[i, j])
        mi, mj = scene.masses[i], scene.masses[j]
        self.i, self.j = i, j
        self.ki = (1.0 + 1.0 / alpha) * mj / (mi + mj)
        self.kj = (1.0 + 1.0 / alpha) * mi / (mi + mj)
        self.sig = float(scene.sigma[i, j])        # sigma^(d-1), d = 2
        self.coef = self.sig / alpha ** 2
        extra = pair_extra_points(max(self.ki, self.kj))
        vth = max(grids[j].thermal_speed)
        self.width = res.panel_width * vth
        self.rmax = min(res.partner_range, grids[j].c_max) * vth
        self.xg, self.wg = np.polynomial.legendre.leggauss(res.partner + 2 * extra)
        self.th = direction_rule(res.angles + 4 * extra, shift)
        imp = ImpactRule.build(2, res.impact + 2 * extra, max(self.ki, self.kj), shift=shift)
        self.im = (imp.sx.copy(), imp.sy.copy(), imp.W.copy())
        self.centre = np.asarray(grids[j].centre, float)
        # momentum-transfer prefactor of the weak form: -(1+alpha) m_i mu_ji sigma B_3
        self.pref = -(1.0 + alpha) * mi * mj / (mi + mj) * self.sig * angular_b(3, 2)


class CartesianCollisionOperator:
    """All pair terms sum_j J_ij of a scene on Cartesian grids (``grids[i]`` per species)."""

    def __init__(self, scene, grids, res: CartesianResolution = CartesianResolution(),
                 shift: float = 0.5):
        if scene.dimension != 2:
            raise ValueError(f"dimension = {scene.dimension}: Cartesian grids are 2-D only")
        self.scene = scene
        self.grids = list(grids)
        self.res = res
        self.shift = shift
        S = scene.n_species
        self.pairs = [_Pair(i, j, scene, self.grids, res, shift) for i in range(S)
                      for j in range(S)]
        self.calls = 0
        self.corrections = {}
        self.weak_transfer = {}
        self.b1 = angular_b(1, 2)

    def raw_pair(self, u, p):
        """Uncorrected gain, loss frequency and |g| g partner density of pair ``p``."""
        gi, gj = self.grids[p.i], self.grids[p.j]
        ui, uj = np.ascontiguousarray(u[p.i]), np.ascontiguousarray(u[p.j])
        n = ui.shape
        G, nu, mom = np.zeros(n), np.zeros(n), np.zeros(n + (2,))
        gain_loss_pair(ui, gi.geometry, gi.cap(ui), uj, gj.geometry, gj.cap(uj), p.centre,
                       p.rmax, p.width, p.xg, p.wg, p.th[0], p.th[1], p.th[2],
                       p.im[0], p.im[1], p.im[2], p.ki, p.kj, p.coef, p.sig, self.b1, G, nu, mom)
        return G, nu, mom

    def evaluate(self, u):
        """Collision terms for ln f ``u`` (list of (N, N) arrays): returns (Q, nu, gain), each a
        list per species: Q_i = sum_j J_ij, nu_i = sum_j nu_ij, gain_i = sum_j G~_ij."""
        self.calls += 1
        raw = {}
        for p in self.pairs:
            raw[(p.i, p.j)] = self.raw_pair(u, p)
        return self.combine(u, raw)

    def combine(self, u, raw):
        """(Q, nu, gain) of ``evaluate`` from the raw pair terms ``raw`` {(i, j): (G, nu, mom)}
        of ``raw_pair``: the conservative corrections and the sums over partners."""
        f = [np.exp(x) for x in u]
        # momentum change of each uncorrected pair term
        M = {}
        for (i, j), (G, nu, mom) in raw.items():
            g = self.grids[i]
            X, Y = g.mesh
            d = g.weight * (G - nu * f[i])
            M[(i, j)] = self.scene.masses[i] * np.array([(d * X).sum(), (d * Y).sum()])
        Q = [np.zeros_like(x) for x in u]
        nus = [np.zeros_like(x) for x in u]
        gains = [np.zeros_like(x) for x in u]
        for p in self.pairs:
            i, j = p.i, p.j
            G, nu, mom = raw[(i, j)]
            target = np.zeros(2) if i == j else 0.5 * (M[(i, j)] - M[(j, i)])
            Gc, c = self._correct(i, G, nu * f[i], target)
            self.corrections[(i, j)] = c
            Q[i] += Gc - nu * f[i]
            nus[i] += nu
            gains[i] += Gc
            self.weak_transfer[(i, j)] = p.pref * self.grids[i].weight * np.array(
                [(f[i] * mom[..., 0]).sum(), (f[i] * mom[..., 1]).sum()])
        return Q, nus, gains

    def _correct(self, i, G, loss, target):
        g = self.grids[i]
        X, Y = g.mesh
        xi = (X - g.centre[0]) / g.thermal_speed[0]
        eta = (Y - g.centre[1]) / g.thermal_speed[1]
        W = g.weight
        m = self.scene.masses[i]
        psi = (np.ones_like(X), X, Y)
        phi = (np.ones_like(X), xi, eta)
        A = np.array([[W * (G * a * b).sum() for b in phi] for a in psi])
        rhs = np.array([W * loss.sum(), W * (X * loss).sum() + target[0] / m,
                        W * (Y * loss).sum() + target[1] / m])
        c = np.linalg.solve(A, rhs)
        return G * (c[0] + c[1] * xi + c[2] * eta), c
