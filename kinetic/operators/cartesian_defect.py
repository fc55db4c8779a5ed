"""Quadrature defect of the Cartesian steady residual, carried between grids
(docs/numerics.md#steady-solver).

With R_q^N the relative residual of ``solvers.newton_krylov.Problem`` on an N x N grid with
collision quadrature q, the accurate equations R_a^N(u) = 0 are replaced by

    R_c^N(u) + I_{M -> N} d_M = 0,   d_M = R_a^M(u_M) - R_c^M(u_M),

a cheap quadrature c on the fine grid N plus the defect d_M of the cheap quadrature measured
once on a coarser grid M (same extent, centres and scales) at a state u_M near its solution,
carried to the fine nodes by the grid interpolant I (``cartesian_jacobian.lagrange_matrix``,
per axis). The quadrature error of a relative residual is a smooth function of velocity and
depends on the state only weakly, so the solution has the accurate quadrature's moments up to
(grid error x quadrature error) and the interpolation error of d (a full-approximation-scheme
tau correction in the quadrature instead of the grid). Cost: one operator call per quadrature
on the coarser grid.
"""
from __future__ import annotations

import numpy as np

from .cartesian_jacobian import lagrange_matrix

__all__ = ["quadrature_defect", "carry_defect"]


def quadrature_defect(accurate, cheap, u) -> list:
    """d = R_a(u) - R_c(u) per species ((N, N) arrays): ``accurate`` and ``cheap`` are
    ``newton_krylov.Problem`` on the same grids, ``u`` ln f (list of (N, N) arrays)."""
    x = np.concatenate([np.asarray(ui, float).ravel() for ui in u])
    Ra, _ = accurate.residual(x)
    Rc, _ = cheap.residual(x)
    return accurate.split(Ra - Rc)


def carry_defect(grids_from, defect, grids_to) -> list:
    """The defect (list of (M, M) arrays on ``grids_from``) at the nodes of ``grids_to``
    (cubic Lagrange per axis, the quadratic beyond the outermost nodes)."""
    out = []
    for gf, d, gt in zip(grids_from, defect, grids_to):
        Px = lagrange_matrix(gf.axes[0], gt.axes[0])
        Py = lagrange_matrix(gf.axes[1], gt.axes[1])
        out.append(Px @ np.asarray(d, float) @ Py.T)
    return out


def defect_corrected(scene, drv, theta, drift, start, cheap, accurate, points=(32, 64),
                     c_max=6.5, tol=(1e-5, 3e-5), coarse_points=16, timer=None):
    """Steady state on ``points[1]`` with the ``cheap`` quadrature and the defect of ``cheap``
    against ``accurate`` measured on ``points[0]``: solve (points[0], cheap) from ``start`` (a
    callable grid_list -> ln f, as in ``anisotropic.solve_on``), d = R_a - R_c at that
    solution, solve (points[1], cheap) with I d as source. Returns the list of
    (stage name, ``anisotropic.Solution`` or None, CPU seconds by ``timer``) and the final
    Solution."""
    import time

    from .. import anisotropic as an
    from ..solvers.newton_krylov import Problem

    timer = timer or time.process_time
    M, N = (int(x) for x in points)
    rows = []
    t = timer()
    sm = an.solve_on(scene, drv, theta, drift, M, c_max, cheap, start, tol[0],
                     coarse_points=coarse_points)
    rows.append((f"{M}^2 cheap", sm, timer() - t))
    t = timer()
    pa = Problem(scene, *an.build(scene, drv, theta, drift, M, c_max, accurate))
    pc = Problem(scene, *an.build(scene, drv, theta, drift, M, c_max, cheap))
    d = quadrature_defect(pa, pc, sm.u)
    rows.append((f"defect {M}^2", None, timer() - t))
    t = timer()
    sn = an.solve_on(scene, drv, theta, drift, N, c_max, cheap, an.transfer_start(sm), tol[1],
                     coarse_points=coarse_points,
                     source=lambda grids: carry_defect(sm.grids, d, grids))
    rows.append((f"{N}^2 cheap + defect", sn, timer() - t))
    return rows, sn
