"""Discrete Boltzmann collision operator of a mixture on per-species radial grids.

For every ordered species pair (i, j) the scene needs,

    J_ij(v_a) = rho_ij G_ij(v_a) - nu_ij(v_a) f_i(v_a),
    nu_ij(v)  = sigma_ij^(d-1) int dw f_j(w) int ds Theta(s.g)(s.g)          (loss frequency),

with the gain G_ij of ``kernels.collision.gain_pair`` (strong form, restituting velocities, log-f
interpolation) and the loss evaluated on exactly the same quadrature samples, so that for
elastic collisions and Maxwellians at a common temperature gain and loss cancel sample by sample
(the elastic Maxwellian is an exact discrete fixed point). The scalar

    rho_ij = sum_a W_a nu_ij(v_a) f_i(v_a) / sum_a W_a G_ij(v_a)      (W_a: RadialGrid.weights)

(equal to 1 up to the quadrature error) makes every pair conserve the number of particles of
species i exactly: sum_a W_a J_ij(v_a) = 0 to round-off. ``rho`` (per pair, last evaluation) is
kept as a diagnostic: |rho - 1| is the gain quadrature's mass error.

Only the pairs a scene has are built: one species -> no cross term. The operator returns the
Jacobian with respect to u = log f, which the Newton phase of the steady solver uses.

Geometry cache: the restituting speeds of the gain's quadrature samples depend only on the grids
and the quadrature, not on u, so the first evaluation stores them per pair
(``kernels.collision.gain_geometry``: 16 bytes per sample, i.e. per node x partner speed x
relative angle x impact vector, plus 8 bytes per node x partner x angle) and every evaluation
takes the gain from that table (``gain_pair_cached``, the same floating-point operations as
``gain_pair``: identical results). Building the tables costs 0.45-0.5 of one direct gain
evaluation (measured at N = 48; much of it the first touch of the new memory, 0.15 on reused
memory) and a cached evaluation 0.65-0.7 of a direct one (the interpolation and the exp of each
sample remain), so the tables pay off from the first evaluation
(tests/benchmarks/operator_cost.py --compare). Memory: at most ``cache_bytes`` per
operator (default ``CACHE_BYTES``, 256 MiB; e.g. 113 MiB for ``spheres_3d`` at N = 48 with the
standard quadrature); pairs whose table does not fit the remaining budget keep the direct
kernel. ``cache_bytes = 0`` switches the cache off.

Table memory is recycled (:class:`TablePool`): an operator's tables live in buffers that the
next operator of the process reuses once nothing refers to them any more.  Memory touched for
the first time is expensive (page faults; on a virtual machine that hands freed pages back to
its host, measured 0.33-0.54 s to fill a fresh 39-71 MiB table that takes 10-18 ms on reused
memory), and a sweep or a pipeline builds a new operator for every grid.
"""
import sys
import threading

import numpy as np

from ..kernels.collision import gain_geometry, gain_pair, gain_pair_cached
from ..kernels.stencil import interp_log, stencil_matrix
from .quadrature import AngleRule, ImpactRule, PartnerRule
from .resolution import Resolution, pair_kick

__all__ = ["CollisionOperator", "Resolution", "pair_extra_points", "CACHE_BYTES", "TablePool",
           "TABLE_POOL"]

#: Default memory cap of one operator's gain geometry tables (bytes); see the module docstring.
CACHE_BYTES = 256 * 2 ** 20


class TablePool:
    """Buffers (flat float64 arrays) for the gain geometry tables, reused between operators.

    ``take(n)`` returns the smallest free buffer of at least ``n`` values, else a new one.  A buffer counts as free when nothing but the pool
    refers to it (every table is a view, which refers to its buffer), so a table still held by
    a live operator, or by anyone else, is never handed out again.  At most ``keep_bytes`` of
    free buffers are kept (the largest are dropped first)."""

    def __init__(self, keep_bytes: int):
        self.keep_bytes = int(keep_bytes)
        self.buffers: list = []
        # one taker at a time: threads of one process (a threaded sweep) share the pool, and a
        # buffer is marked in use only by the reference its taker holds once take() returns
        self._lock = threading.Lock()

    def _free(self) -> list:
        # references to a free buffer: the list, the comprehension's variable, the argument
        return [b for b in self.buffers if sys.getrefcount(b) <= 3]

    def take(self, n: int) -> np.ndarray:
        """A buffer of at least ``n`` float64 values (module docstring); thread-safe."""
        with self._lock:
            return self._take(int(n))

    def _take(self, n: int) -> np.ndarray:
        fits = [b for b in self._free() if b.size >= n]
        if fits:
            return min(fits, key=lambda b: b.size)
        free = sorted(self._free(), key=lambda b: -b.size)
        kept = sum(b.nbytes for b in free)
        while free and kept + 8 * n > self.keep_bytes:
            b = free.pop(0)
            kept -= b.nbytes
            self.buffers = [x for x in self.buffers if x is not b]
        buf = np.empty(int(n))
        self.buffers.append(buf)
        return buf

    @property
    def held_bytes(self) -> int:
        """Memory of every buffer the pool knows (free or in use)."""
        return sum(b.nbytes for b in self.buffers)


#: the process's pool of table memory (free buffers kept: up to one operator's cap)
TABLE_POOL = TablePool(CACHE_BYTES)


def _stencil_matrix(u: np.ndarray, h: float, speeds: np.ndarray) -> np.ndarray:
    """Dense matrix L with (log f)(speeds) = L @ u + offset, for Jacobians."""
    L = np.zeros((speeds.size, u.size))
    stencil_matrix(np.ascontiguousarray(u), h, np.ascontiguousarray(speeds), L)
    return L


def pair_extra_points(kick: float) -> int:
    """Extra quadrature (2 x extra partner points per panel, 2 x extra impact points, 4 x extra
    relative angles) for a pair whose
    restituting kick factor (1 + 1/alpha) mu is large: the gain integrand then concentrates
    on grazing impacts and narrow partner ranges. 0 up to kick = 3 (alpha >= 1/2 for equal
    masses), 1 at alpha = 0.2, 3 at alpha = 0.05 (measured: the partner and impact rules were
    the dominant quadrature errors there; even partner counts converge more regularly)."""
    return int(np.ceil(np.log2(kick / 3.0))) if kick > 3.0 else 0


class _Pair:
    """Precomputed quadrature of one ordered pair (i, j)."""

    def __init__(self, i, j, scene, grids, res: Resolution, shift: float):
        d = scene.dimension
        alpha = float(scene.restitution[i, j])
        mi, mj = scene.masses[i], scene.masses[j]
        mu_ji = mj / (mi + mj)
        mu_ij = mi / (mi + mj)
        self.i, self.j = i, j
        self.ki = (1.0 + 1.0 / alpha) * mu_ji
        self.kj = (1.0 + 1.0 / alpha) * mu_ij
        sig = float(scene.sigma[i, j]) ** (d - 1)
        self.coef = sig / alpha ** 2
        extra = pair_extra_points(max(self.ki, self.kj))
        res = res.for_kick(pair_kick(alpha, mi, mj))
        self.partner = PartnerRule.panels(d, grids[j].thermal_speed,
                                          min(res.partner_range, grids[j].c_max),
                                          res.partner + 2 * extra, split=grids[i].nodes)
        self.angle = AngleRule.build(d, res.angles + 4 * extra, shift=shift)
        self.impact = ImpactRule.build(d, res.impact + 2 * extra, max(self.ki, self.kj),
                                       azimuths=res.azimuths, shift=shift)
        v = grids[i].nodes
        w = self.partner.w
        g = np.sqrt(np.maximum(v[:, None, None] ** 2 + w[:, :, None] ** 2
                               - 2.0 * v[:, None, None] * w[:, :, None]
                               * self.angle.cos[None, None, :], 0.0))
        # K[a, q]: loss frequency kernel, nu_ij(v_a) = sum_q K[a, q] W[a, q] f_j(w[a, q])
        self.K = sig * (g * self.angle.W[None, None, :]).sum(-1) * self.impact.W.sum()
        self.table = None       # (B, X) of kernels.collision.gain_geometry, built on first use

    def table_bytes(self) -> int:
        """Memory of this pair's gain geometry table: 8 bytes per (node, partner, angle) and 16
        per sample (node, partner, angle, impact)."""
        blocks = self.partner.w.size * self.angle.cos.size
        return 8 * blocks + 16 * blocks * self.impact.sx.size

    def build_table(self, gi, gj):
        """The u-independent geometry of the gain's samples on grids ``gi``, ``gj``."""
        ni, nq = self.partner.w.shape
        nt, ns = self.angle.cos.size, self.impact.sx.size
        nb, nx = ni * nq * nt, ni * nq * nt * ns * 2
        buf = TABLE_POOL.take(nb + nx)
        B = buf[:nb].reshape((ni, nq, nt))
        X = buf[nb:nb + nx].reshape((ni, nq, nt, ns, 2))
        del buf
        gain_geometry(gi.h, gj.h, gi.nodes, self.partner.w, self.partner.W,
                      self.angle.cos, self.angle.sin, self.angle.W,
                      self.impact.sx, self.impact.sy, self.impact.W,
                      self.ki, self.kj, self.coef, B, X)
        self.table = (B, X)

    def gain(self, gi, ui, gj, uj, jac, G, dGi, dGj):
        """Add the gain (and, with ``jac``, its Jacobian) into G, dGi, dGj: from the table if
        there is one, else by the direct kernel."""
        if self.table is not None:
            B, X = self.table
            gain_pair_cached(ui, uj, B, X, self.impact.W, jac, G, dGi, dGj)
            return
        gain_pair(ui, gi.h, uj, gj.h, gi.nodes, self.partner.w, self.partner.W,
                  self.angle.cos, self.angle.sin, self.angle.W,
                  self.impact.sx, self.impact.sy, self.impact.sz, self.impact.W,
                  self.ki, self.kj, self.coef, jac, G, dGi, dGj)


class CollisionOperator:
    """All pair terms of sum_j J_ij for a scene on given grids (``grids[i]`` per species).

    ``cache_bytes``: memory cap of the gain geometry tables (None: ``CACHE_BYTES``; 0: none);
    the grids must not change after construction (the tables are built for them)."""

    def __init__(self, scene, grids, res: Resolution = Resolution(), shift: float = 0.5,
                 cache_bytes: int | None = None):
        self.scene = scene
        self.grids = list(grids)
        self.res = res
        S = scene.n_species
        self.pairs = [_Pair(i, j, scene, self.grids, res, shift) for i in range(S) for j in range(S)]
        self.calls = 0
        self.rho = {}
        self.cache_bytes = CACHE_BYTES if cache_bytes is None else int(cache_bytes)

    @property
    def table_bytes(self) -> int:
        """Memory held by the gain geometry tables built so far."""
        return sum(p.table_bytes() for p in self.pairs if p.table is not None)

    def _build_tables(self):
        """Tables for the pairs that fit the remaining budget, in pair order (first use)."""
        left = self.cache_bytes - self.table_bytes
        for p in self.pairs:
            if p.table is None and p.table_bytes() <= left:
                p.build_table(self.grids[p.i], self.grids[p.j])
                left -= p.table_bytes()

    def partner_log_f(self, u, pair):
        j = pair.j
        out = np.empty(pair.partner.w.size)
        interp_log(u[j], self.grids[j].h, pair.partner.w.ravel(), out)
        return out.reshape(pair.partner.w.shape)

    def evaluate(self, u, jac: bool = False):
        """Collision terms for log-densities ``u`` (list of nodal arrays).

        Returns ``Q`` (list, sum_j J_ij at the nodes of species i), ``nu`` (list, total loss
        frequency), and when ``jac`` the block Jacobian ``J[i][k] = dQ_i / du_k`` (dense).
        """
        if self.calls == 0 and self.cache_bytes > 0:
            self._build_tables()
        self.calls += 1
        S = len(u)
        f = [np.exp(ui) for ui in u]
        Q = [np.zeros_like(ui) for ui in u]
        nu = [np.zeros_like(ui) for ui in u]
        J = [[np.zeros((u[i].size, u[k].size)) for k in range(S)] for i in range(S)] if jac else None
        for p in self.pairs:
            i, j = p.i, p.j
            gi, gj = self.grids[i], self.grids[j]
            ui, uj = np.ascontiguousarray(u[i]), np.ascontiguousarray(u[j])
            Fj = np.exp(self.partner_log_f(u, p))
            nu_ij = (p.K * p.partner.W * Fj).sum(1)
            G = np.zeros(ui.size)
            dGi = np.zeros((ui.size, ui.size)) if jac else np.zeros((1, 1))
            dGj = np.zeros((ui.size, uj.size)) if jac else np.zeros((1, 1))
            p.gain(gi, ui, gj, uj, jac, G, dGi, dGj)
            V = gi.weights
            loss = nu_ij * f[i]
            Lm = V @ loss
            Gm = V @ G
            rho = Lm / Gm
            self.rho[(i, j)] = float(rho)
            Q[i] += rho * G - loss
            nu[i] += nu_ij
            if jac:
                Lj = _stencil_matrix(uj, gj.h, p.partner.w.ravel()).reshape(
                    p.partner.w.shape + (uj.size,))
                dnu_duj = np.einsum("aq,aqk->ak", p.K * p.partner.W * Fj, Lj)
                dLm_dui = V * loss
                dLm_duj = (V * f[i]) @ dnu_duj
                drho_dui = (dLm_dui - rho * (V @ dGi)) / Gm
                drho_duj = (dLm_duj - rho * (V @ dGj)) / Gm
                J[i][i] += rho * dGi + np.outer(G, drho_dui) - np.diag(loss)
                J[i][j] += rho * dGj + np.outer(G, drho_duj) - f[i][:, None] * dnu_duj
        return Q, nu, J
