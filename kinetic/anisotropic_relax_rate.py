"""Right-hand side and gauge of the anisotropic relaxation (kinetic.anisotropic_relax) on
Cartesian grids (d = 2, docs/physics.md#anisotropy):

    d f_i/dt = sum_j J_ij[f_i, f_j] + beta_i div_v(v f_i) + sum_k D_ik d^2 f_i/dv_k^2
               - (F_i / m_i) . grad_v f_i,

with the operators ``operators.cartesian_collision`` and ``operators.cartesian_fp`` (both
conserve mass per species exactly; the pairs conserve total momentum exactly, the bath gives
exactly sum W m_i v FP_i = n_i F_i - beta_i P_i).

Unknowns: f_i at every node of species i's grid (``__call__``). The operators take ln f; a
state with f <= 0 at any node (an explicit stage beyond the tail's time scale), a non-finite
one or one the operators cannot take has a NaN rate, so that the integrator rejects the step
(scipy's Runge-Kutta methods then cut it by 5): every accepted state is positive. The discrete
mass rate sum W (Q_i + FP_i) is zero to round-off, so a Runge-Kutta step keeps the mass per
species to round-off; the total momentum obeys the linear law dP/dt = sum_i n_i F_i - beta P
to the step's local error.

Gauge (``gauged`` on f, ``physical`` on ln f): the maximum-entropy projection

    ln f_i -> ln f_i + a_i + m_i lambda . v,

a_i fixing the mass, sum W f_i = n_i, and the common 2-vector lambda (the Lagrange multiplier
of the total momentum) fixing the total momentum P = sum_i m_i sum W v f_i to its exact value
P*(t) where that is known in closed form: when all species have the same friction beta (recipe
2, white noise, no bath),

    dP/dt = sum_i n_i F_i - beta P  =>  P*(t) = P_inf + (P(0) - P_inf) e^(-beta t),
    P_inf = sum_i n_i F_i / beta   (beta = 0: P*(t) = P(0), collisions alone conserve it).

With unequal frictions (recipe 1 with unequal masses) only the mass is gauged. Along the exact
solution the gauge is zero (the exact flow has these invariants); applied after every step it
removes the integrator's error from the invariants (mass per species and total momentum exact
to round-off at every step). kinetic.anisotropic_implicit uses the same gauge.
"""
from __future__ import annotations

import numpy as np

from .operators.cartesian_collision import CartesianCollisionOperator
from .operators.cartesian_fp import CartesianFokkerPlanck

__all__ = ["CartesianRate", "momentum_law"]


def momentum_law(scene, drv, P0):
    """Callable t -> exact total momentum P*(t) (2,), or None where the frictions differ."""
    beta = np.asarray(drv.friction, float)
    if not np.all(beta == beta[0]):
        return None
    b = float(beta[0])
    drive = (np.asarray(scene.densities, float)[:, None] * drv.force).sum(0)
    P0 = np.asarray(P0, float).copy()
    if b == 0.0:
        return lambda t: P0 + t * drive
    P_inf = drive / b
    return lambda t: P_inf + (P0 - P_inf) * np.exp(-b * t)


class CartesianRate:
    """d f/dt and the gauge (module docstring) on fixed ``grids``."""

    def __init__(self, scene, drv, grids, res, law=None):
        self.scene, self.drv, self.grids = scene, drv, list(grids)
        self.op = CartesianCollisionOperator(scene, self.grids, res)
        self.fps = [CartesianFokkerPlanck(g, drv.friction[i], drv.diffusion[i], drv.accel[i])
                    for i, g in enumerate(self.grids)]
        self.n = np.asarray(scene.densities, float)
        self.m = np.asarray(scene.masses, float)
        self.sizes = [g.points ** 2 for g in self.grids]
        self.off = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        self.law = law
        self.lam = np.zeros(2)
        self.evals = 0
        self.nu = None              # collision frequencies of the last evaluation

    # ---------------------------------------------------------------- state <-> f
    def split(self, y):
        return [np.asarray(y[self.off[i]:self.off[i + 1]]).reshape(g.points, g.points)
                for i, g in enumerate(self.grids)]

    def _normalise(self, ys, lam):
        """ln f_i = y_i + m_i lam . v + a_i with the masses exact."""
        u = []
        for g, yi, m, n in zip(self.grids, ys, self.m, self.n):
            X, Y = g.mesh
            z = yi + m * (lam[0] * X + lam[1] * Y)
            top = z.max()
            u.append(z + (np.log(n / (g.weight * np.exp(z - top).sum())) - top))
        return u

    def momentum(self, u):
        """Total momentum sum_i m_i sum W v f_i (2,)."""
        P = np.zeros(2)
        for g, ui, m in zip(self.grids, u, self.m):
            X, Y = g.mesh
            f = g.weight * np.exp(ui)
            P += m * np.array([(f * X).sum(), (f * Y).sum()])
        return P

    def physical(self, y, t):
        """ln f per species (list of (N, N)) of ln f ``y`` (flattened) with the gauge for
        time t applied."""
        ys = self.split(y)
        if self.law is None:
            return self._normalise(ys, np.zeros(2))
        target = self.law(t)
        for lam0 in (self.lam, np.zeros(2)):
            u, lam, ok = self._gauge_momentum(ys, target, lam0.copy())
            if ok:
                self.lam = lam          # the next call starts from the last converged one
                return u
        # no multiplier found (a wild Newton iterate of the integrator): a state whose rate is
        # NaN, so that the integrator rejects it; the stored multiplier stays as it was
        return [np.full_like(ui, np.nan) for ui in u]

    def _gauge_momentum(self, ys, target, lam):
        """Newton's iteration for lambda (the total momentum on ``target``): (u, lam, ok)."""
        scale = sum(m * n for m, n in zip(self.m, self.n)) * max(
            max(g.thermal_speed) for g in self.grids)
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(30):
                u = self._normalise(ys, lam)
                G = self.momentum(u) - target
                if not np.all(np.isfinite(G)):
                    return u, lam, False
                if np.max(np.abs(G)) <= 4e-16 * scale:
                    return u, lam, True
                H = np.zeros((2, 2))      # d P / d lam = sum_i m_i^2 n_i Cov_i(v)
                for g, ui, m, n in zip(self.grids, u, self.m, self.n):
                    X, Y = g.mesh
                    w = g.weight * np.exp(ui) / n
                    dx, dy = X - (w * X).sum(), Y - (w * Y).sum()
                    C = np.array([[(w * dx * dx).sum(), (w * dx * dy).sum()],
                                  [(w * dx * dy).sum(), (w * dy * dy).sum()]])
                    H += m * m * n * C
                try:
                    step = np.linalg.solve(H, G)
                except np.linalg.LinAlgError:
                    return u, lam, False
                lam = lam - step
                if np.max(np.abs(step)) * scale < 1e-15 * np.max(np.abs(np.diag(H))):
                    u = self._normalise(ys, lam)
                    return u, lam, bool(np.all(np.isfinite(lam)))
        return u, lam, False

    # ---------------------------------------------------------------- rate in f
    def log_f(self, f):
        """ln f per species (list of (N, N)) of a positive f (flattened)."""
        return [np.log(fi) for fi in self.split(f)]

    def gauged(self, f, t):
        """f (flattened) with the gauge for time t applied; None where it finds no
        multiplier."""
        u = self.physical(np.concatenate([a.ravel() for a in self.log_f(f)]), t)
        if not all(np.all(np.isfinite(ui)) for ui in u):
            return None
        return np.concatenate([np.exp(ui).ravel() for ui in u])

    def __call__(self, t, f):
        """d f/dt at the nodes (flattened) for f (flattened): one collision-operator call;
        NaN for a state that is not positive and finite or that the operators cannot take."""
        bad = np.full(np.size(f), np.nan)
        if not (np.all(np.isfinite(f)) and np.all(f > 0)):
            return bad
        u = self.log_f(f)
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                Q, nu, _ = self.op.evaluate(u)
                r = np.concatenate([(Qi + fp.evaluate(ui)).ravel()
                                    for Qi, fp, ui in zip(Q, self.fps, u)])
        except np.linalg.LinAlgError:
            return bad
        finally:
            self.evals += 1
        self.nu = nu
        return r

    def relative_rate(self, r, f):
        """max_i |d f_i/dt| / (nu_i f_i) (the steady solver's residual measure) for the rate
        ``r`` at f, with nu of the last evaluation."""
        if self.nu is None:
            return np.inf
        return max(float(np.max(np.abs(a) / (b.ravel() * c)))
                   for a, b, c in zip(np.split(r, self.off[1:-1]), self.nu,
                                      np.split(f, self.off[1:-1])))
