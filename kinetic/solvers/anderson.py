"""Anderson-accelerated preconditioned Richardson iteration for the Cartesian steady states
(docs/numerics.md#steady-solver).

The plain iteration (``preconditioned_richardson``: depth 0), x <- x + g(x) with the
preconditioned correction g(x) = -M^-1 R(x) (M the problem's preconditioner at the start,
formed once), contracts at the rate of I - M^-1 J: about 0.1 on isotropic scenes with the
two-level preconditioner, about 0.35 on the anisotropic bath [1.5, 0.5]. Anderson mixing of
depth m combines the last m + 1 corrections,

    x <- x + g_k - (dX + dG) gamma,   gamma = argmin || g_k - dG gamma ||_2,

dX, dG the differences of the last iterates and corrections (type II, no damping). Near the
solution the map is affine and this is GMRES on M^-1 J with a restart every m steps, without
the Jacobian-vector products of Newton-Krylov: still one operator call per iteration. The step
goes through the same safeguard as the plain iteration (ln f where f grows, f where it
shrinks, at most 5 e-folds per node); a step whose max residual grows is rejected and the
iteration restarts from the last accepted iterate with an empty history (one call lost); a
rejected plain step ends it.

Sources: D. G. Anderson, J. ACM 12, 547 (1965); H. F. Walker and P. Ni, SIAM J. Numer. Anal. 49,
1715 (2011) (the type II form above and its equivalence to GMRES for affine maps).
"""
from __future__ import annotations

import numpy as np

from .newton_krylov import NKResult, _log_step

__all__ = ["anderson_richardson", "preconditioned_richardson"]


def _mixed_step(g, dX, dG):
    """The Anderson step from the correction ``g`` and the difference histories."""
    if not dX:
        return g
    A = np.array(dG).T
    gamma, *_ = np.linalg.lstsq(A, g, rcond=None)
    return g - (np.array(dX).T + A) @ gamma


def anderson_richardson(problem, u0, tol=1e-5, max_iter=8, depth=3, progress=None,
                        small=None, first=None):
    """Steady state of ``problem`` (a ``newton_krylov.Problem``) from ``u0`` (list of arrays)
    by the Anderson-accelerated preconditioned Richardson iteration of depth ``depth`` (0: the
    plain iteration). Stops (converged) when the max relative residual is below ``tol`` or
    ``small(x, g)`` is true for the iterate x and its next correction g (a test on the
    observables that the correction would still move; None: the residual alone), after
    ``max_iter`` iterations (rejected steps included) or when a plain step is rejected.
    ``progress(k, max residual)`` after every accepted step. ``first``: (R, aux) of
    ``problem.residual`` at ``u0`` where the caller has it already (one operator call saved).
    Returns an ``NKResult`` with
    ``newton_steps`` the number of iterations and ``last_residual`` the residual vector at the
    result."""
    calls0 = problem.op.calls
    x = np.concatenate([np.asarray(u, float).ravel() for u in u0])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        R, aux = problem.residual(x) if first is None else first
        r = float(np.abs(R).max())
        M = problem.preconditioner(x, aux)
        g = -M.matvec(R)
        dX, dG = [], []
        k = 0
        done = r < tol or (small is not None and bool(small(x, g)))
        while not done and k < max_iter and np.isfinite(r):
            k += 1
            plain = not dX
            trial = x + _log_step(np.minimum(_mixed_step(g, dX, dG), 5.0))
            Rt, _ = problem.residual(trial)
            rt = float(np.abs(Rt).max())
            if not np.isfinite(rt) or rt >= r:
                if plain:
                    break
                dX, dG = [], []
                continue
            gt = -M.matvec(Rt)
            if depth > 0:
                dX.append(trial - x)
                dG.append(gt - g)
                dX, dG = dX[-depth:], dG[-depth:]
            x, R, r, g = trial, Rt, rt, gt
            done = r < tol or (small is not None and bool(small(x, g)))
            if progress is not None:
                progress(k, r)
    conv = bool(done)
    msg = (f"converged: max relative residual {r:.2e}" + (f" < {tol:.1e}" if r < tol else
           ", the observables' next correction below the tolerance") if conv else
           f"not converged after {k} {'Anderson-Richardson' if depth else 'preconditioned'} "
           f"iterations: max relative residual {r:.2e}")
    return NKResult(problem.split(x), conv, r, k, problem.op.calls - calls0, 0, msg, R)


def preconditioned_richardson(problem, u0, tol=1e-5, max_iter=8, progress=None):
    """Steady state by x <- x - M^-1 R(x), M the problem's preconditioner at the start (formed
    once): :func:`anderson_richardson` of depth 0. One operator call per iteration and no
    Jacobian-vector products; converges linearly at the rate ||I - M^-1 J|| (about 0.1 for the
    two-level preconditioner from a start interpolated from a coarser level, measured on
    paper_default). Stops when the max relative residual is below ``tol``, when it grows, or
    after ``max_iter`` iterations."""
    return anderson_richardson(problem, u0, tol=tol, max_iter=max_iter, depth=0,
                               progress=progress)
