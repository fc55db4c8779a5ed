"""Linear solves of the BDF's Newton iteration for the anisotropic relaxation: the sparse local
factor alone at small steps, preconditioned GMRES with exact Jacobian-vector products at large
ones (docs/numerics.md#steady-solver for the same pieces in the steady solver).

scipy's BDF solves (I - c J) dy = b in every Newton iteration with the factor of I - c J for its
Jacobian J. Ours (kinetic.anisotropic_relax_rate.CartesianRate.jac) is the local part only: the
gain's dependence on the partner nodes is missing, and I - c J_loc is a good approximation of
the true matrix only while c nu << 1 (nu the collision frequency). At larger steps the Newton
iteration with it converges slowly or not at all, and the error control would keep the steps at
a fraction of the collision time for the whole run (the bath time is 1/beta ~ 60 collision
times). So, where c max(nu) > ``krylov_above``, the solve is done by GMRES on the true matrix,

    (I - c J) v = v - c (rate(y + eps v) - rate(y)) / eps      (one operator call each),

at the current Newton iterate y (the rate's last evaluation), right-preconditioned by the same
sparse factor (SuperLU), to a relative residual ``rtol``, at most ``maxiter`` iterations. This
makes the BDF's Newton iteration an inexact Newton-Krylov method; the error control is
scipy's own.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres, splu

__all__ = ["KrylovSolves"]


class KrylovSolves:
    """Replacement of a scipy BDF's ``lu`` / ``solve_lu`` pair (module docstring)."""

    def __init__(self, solver, rate, krylov_above=0.3, rtol=1e-3, maxiter=20):
        self.solver, self.rate = solver, rate
        self.krylov_above, self.rtol, self.maxiter = krylov_above, rtol, maxiter
        self.krylov_solves = self.krylov_iterations = 0
        solver.lu = self.lu
        solver.solve_lu = self.solve

    def lu(self, A):
        """The factor of A = I - c J and the step's c (recovered from A and J)."""
        self.solver.nlu += 1
        J = self.solver.J
        dJ = J.diagonal()
        k = int(np.argmax(np.abs(dJ)))
        c = float((1.0 - A.diagonal()[k]) / dJ[k]) if dJ[k] != 0 else 0.0
        nu = self.rate.nu_max()
        return splu(A.tocsc()), c, c * nu > self.krylov_above

    def solve(self, LU, b):
        factor, c, krylov = LU
        if not krylov:
            return factor.solve(b)
        t, y, r = self.rate.last
        cache = self.rate._cache
        scale = 1e-7 * (1.0 + np.sqrt(np.mean(y * y)))

        def matvec(v):
            nv = np.sqrt(np.mean(v * v))
            if nv == 0.0:
                return np.zeros_like(v)
            e = scale / nv
            return v - c * (self.rate(t, y + e * v) - r) / e

        count = [0]
        n = b.size
        A = LinearOperator((n, n), matvec=matvec)
        M = LinearOperator((n, n), matvec=factor.solve)
        x, _ = gmres(A, b, x0=factor.solve(b), rtol=self.rtol, restart=self.maxiter, maxiter=1,
                     M=M, callback=lambda _: count.__setitem__(0, count[0] + 1),
                     callback_type="pr_norm")
        self.rate.last, self.rate._cache = (t, y, r), cache   # the iterate's, not a perturbed one
        self.krylov_solves += 1
        self.krylov_iterations += count[0]
        return x
