"""The right-hand side of the time-dependent homogeneous equation on radial grids, with its exact
Jacobian in normalised ln f (mass exact by construction), and the scaling drift of the cooling
frame.  Used by the relaxation integrator (:mod:`kinetic.relaxation`) and the cooling state
(:mod:`kinetic.cooling`).  docs/physics.md#cooling-state.
"""
from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from .grid.radial import RadialGrid
from .operators.collision import CollisionOperator, Resolution
from .operators.fokker_planck import FokkerPlanck

__all__ = ["ScalingDrift", "KineticRate"]


class ScalingDrift(FokkerPlanck):
    """div_c(c f) at the nodes: the Fokker-Planck operator with unit friction and no diffusion.

    Point values from the log-derivative form of ``FokkerPlanck.evaluate`` with D = 0,
    (div(c f)) / f = d + c u', u' by its fourth-order differences, then the same uniform
    conservative correction (sum_a W_a out_a = 0 exactly). The parent returns zero for D = 0,
    hence this override of ``evaluate`` only."""

    def __init__(self, grid: RadialGrid):
        super().__init__(grid, 1.0, 0.0)

    def evaluate(self, u: np.ndarray, jac: bool = False):
        d, v, V = self.grid.dim, self.grid.nodes, self.grid.weights
        f = np.exp(u)
        F = f * (d + v * (self.D1 @ u))
        M, S = V @ f, V @ F
        out = F - f * (S / M)
        if not jac:
            return out, None
        dF = f[:, None] * (v[:, None] * self.D1) + np.diag(F)
        dcorr = np.diag(f * (S / M)) + np.outer(f, ((V @ dF) * M - S * (V * f)) / M ** 2)
        return out, dF - dcorr


class KineticRate:
    """Right-hand side dy/dt and its exact Jacobian for the state y = (ln f_1, ..., ln f_S[, ell]).

    ``comoving``: the cooling frame of undriven scenes (module docstring); else the bath of the
    scene. Counts operator evaluations (``evals``) and Jacobians (``jacs``)."""

    def __init__(self, scene, grids, res: Resolution, comoving: bool):
        self.grids = list(grids)
        self.S = len(grids)
        self.n = np.asarray(scene.densities, float)
        self.comoving = comoving
        self.op = CollisionOperator(scene, self.grids, res)
        if comoving:
            self.drift = [ScalingDrift(g) for g in self.grids]
        else:
            self.fp = [FokkerPlanck(g, scene.friction[i], scene.diffusion[i])
                       for i, g in enumerate(self.grids)]
        self.logW = [np.log(g.weights) for g in self.grids]
        self.wE = [m * g.weights * g.nodes ** 2 for m, g in zip(scene.masses, self.grids)]
        sizes = [g.points for g in self.grids]
        self.off = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.size = int(self.off[-1]) + (1 if comoving else 0)
        self.evals = 0
        self.jacs = 0
        self.nu = None
        self.last_s = 0.0

    def split(self, y):
        return [np.asarray(y[self.off[i]:self.off[i + 1]]) for i in range(self.S)]

    def normalised(self, y):
        """ln f_i of the physical (mass-normalised) distributions."""
        return [ui + np.log(self.n[i]) - logsumexp(ui + self.logW[i])
                for i, ui in enumerate(self.split(y))]

    def __call__(self, t, y):
        return self.evaluate(y, False)[0]

    def jac(self, t, y):
        return self.evaluate(y, True)[1]

    def evaluate(self, y, jac=False):
        """(dy/dt, Jacobian or None)."""
        self.evals += 1
        self.jacs += bool(jac)
        u = self.normalised(y)
        f = [np.exp(ui) for ui in u]
        Q, nu, J = self.op.evaluate(u, jac=jac)
        self.nu, self.Q = nu, Q
        S = self.S
        dG = [[None] * S for _ in range(S)]
        if self.comoving:
            lam = float(np.exp(y[-1]))
            Dr = [d.evaluate(ui, jac) for d, ui in zip(self.drift, u)]
            A = sum(w @ q for w, q in zip(self.wE, Q))
            B = sum(w @ dr[0] for w, dr in zip(self.wE, Dr))
            s = -lam * A / B
            G = [lam * Q[i] + s * Dr[i][0] for i in range(S)]
            if jac:
                dA = [sum(self.wE[i] @ J[i][k] for i in range(S)) for k in range(S)]
                dB = [self.wE[k] @ Dr[k][1] for k in range(S)]
                ds = [-lam * (dA[k] * B - A * dB[k]) / B ** 2 for k in range(S)]
                for i in range(S):
                    for k in range(S):
                        dG[i][k] = lam * J[i][k] + np.outer(Dr[i][0], ds[k])
                    dG[i][i] = dG[i][i] + s * Dr[i][1]
            self.last_s = s
        else:
            G = []
            for i in range(S):
                F, dF = self.fp[i].evaluate(u[i], jac=jac)
                G.append(Q[i] + F)
                if jac:
                    for k in range(S):
                        dG[i][k] = J[i][k] + (dF if k == i else 0.0)
        r = [G[i] / f[i] for i in range(S)]
        out = np.concatenate(r + ([np.array([s])] if self.comoving else []))
        if not jac:
            return out, None
        M = np.zeros((self.size, self.size))
        w = [g.weights * fk / nk for g, fk, nk in zip(self.grids, f, self.n)]
        for i in range(S):
            rows = slice(self.off[i], self.off[i + 1])
            for k in range(S):
                blk = dG[i][k] / f[i][:, None]
                if k == i:
                    blk = blk - np.diag(r[i])
                # chain rule through the normalisation: d u'_k / d y_k = I - 1 w_k^T
                M[rows, self.off[k]:self.off[k + 1]] = blk - np.outer(blk.sum(1), w[k])
            if self.comoving:
                M[rows, -1] = r[i]
        if self.comoving:
            for k in range(S):
                M[-1, self.off[k]:self.off[k + 1]] = ds[k] - ds[k].sum() * w[k]
            M[-1, -1] = s
        return out, M


# ------------------------------------------------------------------ initial state
