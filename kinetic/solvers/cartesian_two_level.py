"""Two-level preconditioner of the Cartesian steady solver (docs/numerics.md#steady-solver).

The Newton-Krylov Jacobian of ``newton_krylov.Problem`` is J = L + K: L the local sparse part
(the existing preconditioner), K the nonlocal part of the collision integral (gain and loss
frequency through the partner and restituting velocities, the conservative corrections and
the mass row), dense and smooth in velocity (``operators.cartesian_jacobian``). The
preconditioner is

    M = L + P K_c R,

K_c the nonlocal Jacobian on a coarse grid of the same extent, P the grid interpolant
(coarse -> fine, cubic Lagrange) and R = (row-normalised P^T) the local average (fine ->
coarse), so that K_c acts on the part of a fine vector the coarse grid resolves, as the
integral operator K does. M^-1 by the Woodbury identity,

    M^-1 = L^-1 - Z (I + K_c S)^-1 K_c R L^-1,   Z = L^-1 P,   S = R Z,

one sparse solve per application plus dense products of the coarse size. Without a coarse
grid (``coarse=None``) K is formed on the solve's own grid and M = L + K is factorised densely
(small grids: the pipeline's sizing and first levels). K_c is formed once per solve from the
start (``refresh`` forces a new one at every Newton step). With ``freeze`` (the default on a
coarse grid) the whole preconditioner of the first Newton step (L, Z, S and the Woodbury
matrix) is kept for the later steps of the same pseudo-time shift: the steps from a
transferred start change the Jacobian little, and forming Z = L^-1 P (one sparse solve per
coarse node and species) costs as much as one or two operator calls at N = 64.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, splu

from ..operators.cartesian_jacobian import nonlocal_jacobian, prolongation
from .newton_krylov import Problem

__all__ = ["TwoLevelProblem"]


class TwoLevelProblem(Problem):
    """``Problem`` with the two-level preconditioner; ``coarse`` = (grids, op, fps) of the
    coarse level (same centres, scales and c_max) or None (dense J on the own grid). ``K``:
    the coarse nonlocal Jacobian if already formed (by a solve on another fine grid with the
    same coarse grid and a nearby state), so that it is not formed again."""

    def __init__(self, scene, grids, op, fps, coarse=None, refresh=None, freeze=None,
                 source=None, K=None):
        super().__init__(scene, grids, op, fps, source=source)
        self.scene = scene
        self.coarse = None if coarse is None else Problem(scene, *coarse)
        self.refresh = (coarse is None) if refresh is None else bool(refresh)
        self.freeze = (coarse is not None) if freeze is None else bool(freeze)
        self._frozen = None      # (shift, LinearOperator) of the first Newton step
        self.K = K               # given: another level's, on the same coarse grid
        self.setup_calls = 0     # coarse-level operator calls (of the coarse size)

    def _local(self, u, aux, shift):
        nu, gain = aux
        out = []
        for i, ui in enumerate(u):
            f = np.exp(ui)
            d = -(gain[i] / (nu[i] * f)).ravel() - shift
            out.append(sp.diags(1.0 / nu[i].ravel()) @ self.fps[i].rate_jacobian(ui)
                       + sp.diags(d))
        return out

    def _coarse_K(self, u, aux):
        if self.coarse is None:
            return nonlocal_jacobian(self, u, aux[1], aux[0])
        cp = self.coarse
        uc = [fg.log_f(ui, *cg.mesh) for fg, cg, ui in zip(self.grids, cp.grids, u)]
        _, nu, gain = cp.op.evaluate(uc)
        self.setup_calls += 1
        return nonlocal_jacobian(cp, uc, gain, nu)

    def preconditioner(self, x, aux, shift=0.0):
        if self.freeze and self._frozen is not None and self._frozen[0] == shift:
            return self._frozen[1]
        M = self._build(x, aux, shift)
        if self.freeze:
            self._frozen = (shift, M)
        return M

    def _build(self, x, aux, shift):
        u = self.split(x)
        if self.K is None or self.refresh:
            self.K = self._coarse_K(u, aux)
        L = self._local(u, aux, shift)
        N = self.off[-1]
        if self.coarse is None:
            A = self.K + sp.block_diag(L).toarray()
            lu = la.lu_factor(A, check_finite=False)
            return LinearOperator((N, N), matvec=lambda r: la.lu_solve(lu, r, check_finite=False))
        lus = [splu(Li.tocsc()) for Li in L]
        co = self.coarse.off
        Ps, Rs, Zs = [], [], []
        S = np.zeros((co[-1], co[-1]))
        for i, (fg, cg) in enumerate(zip(self.grids, self.coarse.grids)):
            P = prolongation(cg, fg)
            R = P.T / P.sum(0)[:, None]
            Z = lus[i].solve(P)
            S[co[i]:co[i + 1], co[i]:co[i + 1]] = R @ Z
            Ps.append(P)
            Rs.append(R)
            Zs.append(Z)
        C = la.solve(np.eye(co[-1]) + self.K @ S, self.K, check_finite=False)
        off = self.off

        def apply(r):
            y = [lus[i].solve(r[off[i]:off[i + 1]]) for i in range(len(lus))]
            t = C @ np.concatenate([Rs[i] @ y[i] for i in range(len(lus))])
            return np.concatenate([y[i] - Zs[i] @ t[co[i]:co[i + 1]] for i in range(len(lus))])
        return LinearOperator((N, N), matvec=apply)
