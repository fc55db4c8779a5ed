"""Matrix-free Newton-Krylov for the Cartesian steady states: GMRES (right-preconditioned,
``gmres_right``) on finite-difference Jacobian-vector products, preconditioned by the sparse
local Jacobian (SuperLU) or the two-level preconditioner of ``cartesian_two_level``; a constant mass
term keeps the system regular.  docs/numerics.md#steady-solver.

``newton_krylov`` is longer than 80 lines because the inexact-Newton loop (Eisenstat-Walker
forcing terms, backtracking, stall detection) shares its state across one loop.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, splu

__all__ = ["NKResult", "Problem", "gmres_right", "newton_krylov"]


@dataclass
class NKResult:
    u: list
    converged: bool
    residual: float
    newton_steps: int
    operator_calls: int
    linear_iterations: int
    message: str
    #: the residual vector at ``u`` where the solver has it without another evaluation
    #: (``solvers.anderson``), else None
    last_residual: np.ndarray | None = None


class Problem:
    """Residual of the discrete steady equations on given grids and operators (Cartesian or
    axisymmetric: any grid with ``shape`` and ``mass(f)``)."""

    def __init__(self, scene, grids, op, fps, source=None):
        self.grids, self.op, self.fps = grids, op, fps
        self.n = scene.densities
        self.sizes = [int(np.prod(g.shape)) for g in grids]
        self.off = np.concatenate([[0], np.cumsum(self.sizes)])
        # fixed term added to the residual (a quadrature defect, ``operators.cartesian_defect``)
        self.source = None if source is None else np.concatenate(
            [np.asarray(d, float).ravel() for d in source])

    def split(self, x):
        return [x[self.off[i]:self.off[i + 1]].reshape(g.shape)
                for i, g in enumerate(self.grids)]

    def residual(self, x):
        u = self.split(x)
        Q, nu, gain = self.op.evaluate(u)
        R = []
        for i, ui in enumerate(u):
            f = np.exp(ui)
            mass = (self.grids[i].mass(f) - self.n[i]) / self.n[i]
            R.append(((Q[i] + self.fps[i].evaluate(ui)) / (nu[i] * f) + mass).ravel())
        R = np.concatenate(R)
        return (R if self.source is None else R + self.source), (nu, gain)

    def preconditioner(self, x, aux, shift=0.0):
        nu, gain = aux
        lus = []
        for i, ui in enumerate(self.split(x)):
            f = np.exp(ui)
            d = -(gain[i] / (nu[i] * f)).ravel() - shift
            A = sp.diags(1.0 / nu[i].ravel()) @ self.fps[i].rate_jacobian(ui) + sp.diags(d)
            lus.append(splu(A.tocsc()))

        def apply(r):
            return np.concatenate([lu.solve(r[self.off[i]:self.off[i + 1]])
                                   for i, lu in enumerate(lus)])
        N = self.off[-1]
        return LinearOperator((N, N), matvec=apply)


def gmres_right(A, b, M, rtol, maxiter=40):
    """Right-preconditioned GMRES without restarts: min ||b - A M^-1 y|| over the Krylov space
    of A M^-1 (Arnoldi, modified Gram-Schmidt), stopped when the residual estimate (exact in
    exact arithmetic, no extra product) is below rtol ||b||. Returns (x, iterations); one
    product with A (one operator call) per iteration, none to check the result."""
    beta = float(np.linalg.norm(b))
    if beta == 0.0:
        return np.zeros_like(b), 0
    V, Z = [b / beta], []
    H = np.zeros((maxiter + 1, maxiter))
    y = np.zeros(0)
    for k in range(maxiter):
        Z.append(M.matvec(V[k]))
        w = A.matvec(Z[k])
        for i in range(k + 1):
            H[i, k] = float(w @ V[i])
            w = w - H[i, k] * V[i]
        H[k + 1, k] = float(np.linalg.norm(w))
        e = np.zeros(k + 2)
        e[0] = beta
        y, *_ = np.linalg.lstsq(H[:k + 2, :k + 1], e, rcond=None)
        res = float(np.linalg.norm(H[:k + 2, :k + 1] @ y - e))
        if res <= rtol * beta or H[k + 1, k] <= 1e-14 * beta:
            break
        V.append(w / H[k + 1, k])
    return sum(yi * zi for yi, zi in zip(y, Z)), len(Z)


def _log_step(d):
    """Newton step applied in ln f where f grows and in f where it shrinks (steady.py)."""
    return np.where(d >= 0.0, d, np.log(np.maximum(1.0 + d, 1e-6)))


def newton_krylov(problem, u0, tol=1e-9, max_newton=30, progress=None, eta_max=0.1,
                  eta_fixed=None, max_step=5.0, max_ptc=60):
    """Inexact Newton-Krylov for ``problem.residual`` = 0 from ``u0`` (list of arrays).

    Steps are applied by ``_log_step`` with the growth limited to ``max_step`` e-folds per node
    (a tail node that must rise by many e-folds takes several steps; the bulk keeps its Newton
    step). ``eta_fixed``: a constant GMRES tolerance instead of the Eisenstat-Walker choice.
    When no backtracking step lowers the RMS residual, pseudo-transient continuation takes over
    (as in ``steady``): steps of (J - I/dt) delta = -R with a pseudo time step dt in units of
    each node's collision time, accepted while the RMS residual stays below 10x its value,
    dt grown by switched evolution relaxation (at least 1.25x while the merit falls), back to
    plain Newton once dt exceeds 1e6; at most ``max_ptc`` such steps."""
    calls0 = problem.op.calls
    x = np.concatenate([np.asarray(u, float).ravel() for u in u0])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        R, aux = problem.residual(x)
        r, rms = float(np.abs(R).max()), float(np.sqrt(np.mean(R * R)))
        k, lin, eta, rms_old = 0, 0, eta_max, None
        dt, nptc = None, 0
        while r >= tol and k < max_newton + nptc and np.isfinite(r) and nptc <= max_ptc:
            k += 1
            shift = 0.0 if dt is None else 1.0 / dt
            M = problem.preconditioner(x, aux, shift)
            scale = 1e-7 * (1.0 + np.sqrt(np.mean(x * x)))

            def jv(v, x=x, R=R, shift=shift):
                nv = np.sqrt(np.mean(v * v))
                if nv == 0:
                    return np.zeros_like(v)
                e = scale / nv
                return (problem.residual(x + e * v)[0] - R) / e - shift * v
            if eta_fixed is not None:
                eta = eta_fixed
            elif rms_old is not None and dt is None:
                eta = min(eta_max, max(0.9 * (rms / rms_old) ** 2, 1e-4, 0.5 * tol / rms))
            A = LinearOperator((x.size, x.size), matvec=jv)
            delta, its = gmres_right(A, -R, M, eta if dt is None else 0.1)
            lin += its
            delta = np.minimum(np.nan_to_num(delta, nan=0.0), max_step)
            lam, accepted = 1.0, False
            for _ in range(8 if dt is None else 1):
                trial = x + _log_step(lam * delta)
                try:
                    Rt, auxt = problem.residual(trial)
                    rmst = float(np.sqrt(np.mean(Rt * Rt)))
                except np.linalg.LinAlgError:       # overflow in a trial state
                    rmst = np.inf
                ok = rmst < (1.0 - 1e-4 * lam) * rms if dt is None else rmst < 10.0 * rms
                if np.isfinite(rmst) and ok:
                    accepted = True
                    break
                lam *= 0.5
            if dt is not None:
                nptc += 1
                if not accepted:
                    dt *= 0.25
                    if dt < 1e-6:
                        break
                    continue
                dt *= min(10.0, max(1.25, rms / rmst)) if rmst < rms else 0.5
                if dt > 1e6:
                    dt = None
            elif not accepted:
                dt = 1.0            # switch to pseudo-transient continuation
                continue
            rms_old = rms
            x, R, aux, rms = trial, Rt, auxt, rmst
            r = float(np.abs(R).max())
            if progress is not None:
                progress(k, r)
    conv = bool(r < tol)
    msg = (f"converged: max relative residual {r:.2e} < {tol:.1e}" if conv else
           f"not converged after {k} steps ({nptc} pseudo-transient): max relative residual "
           f"{r:.2e}")
    return NKResult(problem.split(x), conv, r, k, problem.op.calls - calls0, lin, msg)


# ---------------------------------------------------------------- diagnostics
