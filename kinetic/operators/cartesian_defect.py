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
    ``newton_krylov.Problem`` on the same grids (a source of either left out), ``u`` ln f
    (list of (N, N) arrays)."""
    x = np.concatenate([np.asarray(ui, float).ravel() for ui in u])
    d = accurate.residual(x)[0] - cheap.residual(x)[0]
    for pb, sign in ((accurate, -1.0), (cheap, 1.0)):
        if pb.source is not None:
            d = d + sign * pb.source
    return accurate.split(d)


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
                     c_max=6.5, tol=(1e-4, 3e-5), coarse_points=12, max_newton=(30, 10),
                     defect_at_start=False, resolve=True, richardson=True, timer=None):
    """Steady state on ``points[1]`` with the ``cheap`` quadrature and the defect of ``cheap``
    against ``accurate`` measured on ``points[0]`` (grids of ``anisotropic.build``, the
    two-level preconditioner on ``coarse_points``): solve R_c (+ d_0) = 0 on points[0] from
    ``start`` (a callable grid_list -> ln f, as in ``anisotropic.solve_on``; d_0 = R_a - R_c at
    the start with ``defect_at_start``, else no d_0), d = R_a - R_c at that solution, solve
    R_c + I d = 0 on points[1] from its interpolant (with ``resolve``: from the solution of
    R_c + d = 0 on points[0], a start closer to the fine solution), by Newton-Krylov or with
    ``richardson`` by ``solvers.anderson.preconditioned_richardson`` (at most max_newton[1]
    iterations).

    Measured on paper_default (quick against (4, 1.0, 5, 16, 5), the defaults): 32^2 7 + 6
    calls, defect 2 calls, 64^2 4 calls (3 Richardson iterations from a residual of 5e-4);
    Newton-Krylov at 64^2 from the uncorrected start took 6. Error model: the result's
    quadrature error is e_t + c dX, e_t the grid dependence of the defect (its change from
    points[0] to points[1], -1.1e-4 in T_1), dX the error of the state where d was taken and
    c = 0.05 (the defect depends on the state weakly). Returns the list of (stage name,
    ``anisotropic.Solution`` or None, CPU seconds by ``timer``), the coarse-level Solution and
    the fine-level Solution."""
    import time

    from .. import anisotropic_build as an
    from ..solvers.cartesian_two_level import TwoLevelProblem
    from ..solvers.anderson import preconditioned_richardson
    from ..solvers.newton_krylov import Problem, newton_krylov

    timer = timer or time.process_time
    M, N = (int(x) for x in points)
    rows = []
    t = timer()
    grids, op, fps = an.build(scene, drv, theta, drift, M, c_max, cheap)
    pc = TwoLevelProblem(scene, grids, op, fps,
                         coarse=an.build(scene, drv, theta, drift, coarse_points, c_max, cheap))
    pa = Problem(scene, *an.build(scene, drv, theta, drift, M, c_max, accurate))
    u = start(grids)
    if defect_at_start:
        d = quadrature_defect(pa, pc, u)
        pc.source = np.concatenate([x.ravel() for x in d])
        rows.append((f"defect {M}^2 at the start", None, timer() - t))
        t = timer()
    r = newton_krylov(pc, u, tol=tol[0], max_newton=max_newton[0])
    sm = an.Solution(grids, r.u, r, [g.moments(ui, m) for g, ui, m
                                     in zip(grids, r.u, scene.masses)])
    rows.append((f"{M}^2 cheap" + (" + defect" if defect_at_start else ""), sm, timer() - t))
    t = timer()
    d = quadrature_defect(pa, pc, r.u)
    rows.append((f"defect {M}^2", None, timer() - t))
    if resolve:
        # the coarse level of the corrected equations (the preconditioner is kept: a constant
        # source leaves the Jacobian unchanged): a start for points[1] with ~10x smaller
        # residual
        t = timer()
        pc.source = np.concatenate([x.ravel() for x in d])
        r = newton_krylov(pc, r.u, tol=tol[0], max_newton=max_newton[0])
        sm = an.Solution(grids, r.u, r, [g.moments(ui, m) for g, ui, m
                                         in zip(grids, r.u, scene.masses)])
        rows.append((f"{M}^2 cheap + defect", sm, timer() - t))
    t = timer()
    if richardson:
        gn, opn, fpn = an.build(scene, drv, theta, drift, N, c_max, cheap)
        pn = TwoLevelProblem(scene, gn, opn, fpn, source=carry_defect(sm.grids, d, gn),
                             coarse=an.build(scene, drv, theta, drift, coarse_points, c_max,
                                             cheap), K=pc.K)
        r = preconditioned_richardson(pn, an.transfer_start(sm)(gn), tol=tol[1],
                                      max_iter=max_newton[1])
        sn = an.Solution(gn, r.u, r, [g.moments(ui, m) for g, ui, m
                                      in zip(gn, r.u, scene.masses)])
    else:
        sn = an.solve_on(scene, drv, theta, drift, N, c_max, cheap, an.transfer_start(sm),
                         tol[1], coarse_points=coarse_points, max_newton=max_newton[1],
                         source=lambda grids: carry_defect(sm.grids, d, grids))
    rows.append((f"{N}^2 cheap + defect", sn, timer() - t))
    return rows, sm, sn
