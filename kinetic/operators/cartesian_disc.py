"""The quadrature defect of the Cartesian steady residual measured on the fine grid's central
disc (``anisotropic_defect``, option ``defect_disc``; docs/numerics.md#steady-solver).

The defect d = R_a - R_c of a cheap quadrature c against an accurate one a, measured on a coarse
grid and carried to the fine one by interpolation (``cartesian_defect``), misses the part of d
that the coarse grid does not resolve: on the anisotropic bath [1.5, 0.5] a spike two grid
spacings wide at the nodes next to the partner's drift and a bulk part that changes with the
grid, together -4.7e-4 to -1.8e-3 (relative) in the per-axis temperatures at 64 x 64. Here the
accurate quadrature is evaluated on the fine grid itself, at the nodes of the central disc

    ((v_x - c_x) / w_x)^2 + ((v_y - c_y) / w_y)^2 < r^2

(c the grid's centre, w its thermal speeds per axis, r = ``radius``; r = 2.5: 11 % of the
nodes of 64 x 64, about half a cheap operator call), the cheap one at the others, and the
conservative corrections of the pair terms (``cartesian_collision``) are formed on these mixed
raw terms: the residual R_h of this mixed quadrature minus R_c is the defect on the disc.
Outside the disc the carried defect stays (the far tails, where the fine grid's own defect is
noise that makes the Richardson iteration stall).
"""
from __future__ import annotations

import numpy as np

from ..kernels.cartesian import gain_loss_nodes
from .cartesian_collision import _Pair

__all__ = ["disc_mask", "disc_defect"]


def disc_mask(grid, radius) -> np.ndarray:
    """Boolean (N, N) mask of the nodes of ``grid`` inside the disc of ``radius`` thermal
    speeds (per axis) about its centre."""
    X, Y = grid.mesh
    xi = (X - grid.centre[0]) / grid.thermal_speed[0]
    eta = (Y - grid.centre[1]) / grid.thermal_speed[1]
    return xi * xi + eta * eta < radius * radius


class _Fixed:
    """Stand-in operator that returns given (Q, nu, gain): a ``Problem``'s residual formula on
    terms computed elsewhere."""

    def __init__(self, terms):
        self.terms, self.calls = terms, 0

    def evaluate(self, u):
        return self.terms


def disc_defect(problem, accurate, radius, u):
    """(defect, R_c, aux_c, masks) at ln f ``u`` (list of (N, N) arrays) for ``problem``, a
    ``newton_krylov.Problem`` with the cheap operator (its source left out): the defect
    R_h - R_c per species ((N, N) arrays; see the module docstring), the cheap residual R_c(u)
    (flattened, without the source) with its (nu, gain), and the disc masks. Costs one cheap
    operator call (counted) plus the accurate quadrature ``accurate`` on the disc nodes."""
    from ..solvers.newton_krylov import Problem

    op, scene, grids = problem.op, problem.op.scene, problem.grids
    masks = [disc_mask(g, radius) for g in grids]
    nodes = [np.ascontiguousarray(np.argwhere(m)) for m in masks]
    op.calls += 1
    raw_c = {(p.i, p.j): op.raw_pair(u, p) for p in op.pairs}
    raw_h = {}
    for p in op.pairs:
        q = _Pair(p.i, p.j, scene, grids, accurate, op.shift)
        gi, gj = grids[p.i], grids[p.j]
        ui, uj = np.ascontiguousarray(u[p.i]), np.ascontiguousarray(u[p.j])
        G, nu, mom = (np.zeros_like(x) for x in raw_c[(p.i, p.j)])
        gain_loss_nodes(nodes[p.i], ui, gi.geometry, gi.cap(ui), uj, gj.geometry, gj.cap(uj),
                        q.centre, q.rmax, q.width, q.xg, q.wg, q.th[0], q.th[1], q.th[2],
                        q.im[0], q.im[1], q.im[2], q.ki, q.kj, q.coef, q.sig, op.b1, G, nu, mom)
        m = masks[p.i]
        raw_h[(p.i, p.j)] = tuple(np.where(m[(...,) + (None,) * (a.ndim - 2)], a, c)
                                  for a, c in zip((G, nu, mom), raw_c[(p.i, p.j)]))
    x = np.concatenate([np.asarray(ui, float).ravel() for ui in u])
    terms_h = op.combine(u, raw_h)
    terms_c = op.combine(u, raw_c)     # last: the operator's diagnostics are the cheap ones
    R_h, _ = Problem(scene, grids, _Fixed(terms_h), problem.fps).residual(x)
    R_c, aux = Problem(scene, grids, _Fixed(terms_c), problem.fps).residual(x)
    return problem.split(R_h - R_c), R_c, aux, masks
