"""Steady state of the discrete kinetic equation: positivity-preserving Picard steps, then Newton.

Unknowns: u_i = log f_i at the nodes of each species' grid (so f > 0 always). For each species

    Q_i(u) = sum_j J_ij + A_i f_i = 0,     sum_a V_a f_i(v_a) = n_i,

with A_i the Fokker-Planck matrix. The residual is measured relative to the loss rate,
R_i = Q_i / (nu_i f_i), so the tail counts as much as the bulk.

1. Picard (an implicit step with infinite time step): (diag(nu_i) - A_i) f_i^new = gain_i(f),
   an M-matrix system, so f^new > 0 for any positive gain; then the mass is reset to n_i.
2. Newton on R(u) = 0 with the mass constraints appended (least squares on the stacked system,
   which is consistent because the pair operators conserve mass exactly), with backtracking.

Stops when max |R| < ``tol``; reports the number of operator evaluations and the history.
"""
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded


@dataclass
class SteadyResult:
    u: list
    converged: bool
    message: str
    residual: float
    picard_steps: int
    newton_steps: int
    operator_calls: int
    history: list = field(default_factory=list)


def _tridiag_solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    ab = np.zeros((3, n))
    ab[0, 1:] = np.diag(M, 1)
    ab[1] = np.diag(M)
    ab[2, :-1] = np.diag(M, -1)
    return solve_banded((1, 1), ab, b)


class SteadySolver:
    """Steady solver for a collision operator ``op`` and FP matrices ``fp`` (one per species)."""

    def __init__(self, op, fp, grids, densities, progress=None):
        self.op = op
        self.fp = fp
        self.grids = grids
        self.n = np.asarray(densities, float)
        self.progress = progress

    def _normalise(self, u):
        return [ui + np.log(self.n[i] / (self.grids[i].volumes @ np.exp(ui))) for i, ui in enumerate(u)]

    def residual(self, u, jac=False):
        Q, nu, J = self.op.evaluate(u, jac=jac)
        R = []
        for i, ui in enumerate(u):
            f = np.exp(ui)
            gain = Q[i] + nu[i] * f
            Q[i] = Q[i] + self.fp[i] @ f
            if jac:
                J[i][i] = J[i][i] + self.fp[i] * f[None, :]
            R.append(Q[i] / (nu[i] * f))
            Q[i] = gain
        return R, nu, Q, J

    def picard(self, u):
        R, nu, gain, _ = self.residual(u)
        new = []
        for i in range(len(u)):
            M = np.diag(nu[i]) - self.fp[i]
            f = _tridiag_solve(M, gain[i])
            new.append(np.log(np.maximum(f, 1e-300)))
        return self._normalise(new), max(np.abs(r).max() for r in R)

    def newton_step(self, u):
        R, nu, _, J = self.residual(u, jac=True)
        S = len(u)
        sizes = [ui.size for ui in u]
        off = np.concatenate([[0], np.cumsum(sizes)])
        N = off[-1]
        A = np.zeros((N + S, N))
        b = np.zeros(N + S)
        for i in range(S):
            f = np.exp(u[i])
            scale = 1.0 / (nu[i] * f)
            for k in range(S):
                A[off[i]:off[i + 1], off[k]:off[k + 1]] = J[i][k] * scale[:, None]
            b[off[i]:off[i + 1]] = -R[i]
            V = self.grids[i].volumes
            A[N + i, off[i]:off[i + 1]] = V * f / self.n[i]
            b[N + i] = -(V @ f - self.n[i]) / self.n[i]
        delta = np.linalg.lstsq(A, b, rcond=None)[0]
        return [delta[off[i]:off[i + 1]] for i in range(S)], max(np.abs(r).max() for r in R)

    def res_norm(self, u):
        R, _, _, _ = self.residual(u)
        return max(np.abs(r).max() for r in R)

    def solve(self, u0, tol=1e-10, picard_steps=3, max_newton=30, max_step=3.0) -> SteadyResult:
        u = self._normalise([np.asarray(x, float).copy() for x in u0])
        hist = []
        calls0 = self.op.calls
        npic = 0
        for _ in range(picard_steps):
            u, r = self.picard(u)
            npic += 1
            hist.append(("picard", r))
        nnew = 0
        r = self.res_norm(u)
        hist.append(("eval", r))
        converged = r < tol
        while not converged and nnew < max_newton:
            delta, r0 = self.newton_step(u)
            nnew += 1
            big = max(np.abs(d).max() for d in delta)
            lam = min(1.0, max_step / big) if big > 0 else 1.0
            accepted = False
            for _ in range(8):
                trial = self._normalise([ui + lam * di for ui, di in zip(u, delta)])
                rt = self.res_norm(trial)
                if np.isfinite(rt) and rt < r0 * (1 - 1e-4 * lam) or rt < tol:
                    accepted = True
                    break
                lam *= 0.5
            if not accepted:
                # fall back to a positivity-preserving Picard step
                trial, rt = self.picard(u)
                rt = self.res_norm(trial)
                npic += 1
            u, r = trial, rt
            hist.append(("newton", r, lam))
            if self.progress is not None:
                self.progress(nnew, r)
            converged = r < tol
        if converged:
            msg = f"converged: max relative residual {r:.2e} < {tol:.1e}"
        elif not np.isfinite(r):
            msg = "failed: residual is not finite"
        else:
            msg = f"not converged after {nnew} Newton steps: residual {r:.2e} >= tol {tol:.1e}"
        return SteadyResult(u=u, converged=bool(converged), message=msg, residual=float(r),
                            picard_steps=npic, newton_steps=nnew,
                            operator_calls=self.op.calls - calls0, history=hist)
