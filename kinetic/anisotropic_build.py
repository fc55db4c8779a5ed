"""Building blocks of the Cartesian steady pipeline (kinetic.anisotropic): grids and operators
for given temperatures and drifts, one steady solve on them, starts and transfers between grids,
the scalar observables of a solution.  Kept apart from the pipeline so that the defect
correction (kinetic.anisotropic_defect, operators.cartesian_defect) uses them without importing
the pipeline that calls it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .grid.cartesian import CartesianGrid
from .operators.cartesian_collision import CartesianCollisionOperator, CartesianResolution
from .operators.cartesian_fp import CartesianFokkerPlanck
from .solvers.newton_krylov import NKResult, Problem, newton_krylov

__all__ = ["refined", "build", "Solution", "scalars", "solve_on", "maxwellian_start",
           "transfer_start"]


def refined(res: CartesianResolution) -> CartesianResolution:
    return replace(res, partner=res.partner + 2, angles=res.angles + 8, impact=res.impact + 2)


def build(scene, drv, theta, drift, points, c_max, res, shift=0.5):
    """Grids (centred at ``drift``, scaled to ``theta`` per axis), collision and bath operators;
    ``drv``: an ``anisotropic.Driving``."""
    m = scene.masses
    grids = [CartesianGrid(int(points), tuple(map(float, drift[i])),
                           tuple(float(np.sqrt(2 * theta[i][k] / m[i])) for k in range(2)),
                           float(c_max)) for i in range(scene.n_species)]
    op = CartesianCollisionOperator(scene, grids, res, shift=shift)
    fps = [CartesianFokkerPlanck(g, drv.friction[i], drv.diffusion[i], drv.accel[i])
           for i, g in enumerate(grids)]
    return grids, op, fps


# ---------------------------------------------------------------- pipeline
@dataclass
class Solution:
    grids: list
    u: list
    result: NKResult
    moments: list


def scalars(scene, sol: Solution) -> dict:
    mo = sol.moments
    out = {"temperature": np.array([x["temperature"] for x in mo]),
           "temperature_axis": np.array([x["temperature_axis"] for x in mo]),
           "drift_velocity": np.array([x["drift"] for x in mo]),
           "a2": np.array([x["a2"] for x in mo]), "a3": np.array([x["a3"] for x in mo])}
    if scene.n_species >= 2:
        out["temperature_ratio"] = np.array(out["temperature"][0] / out["temperature"][1])
    return out


def solve_on(scene, drv, theta, drift, points, c_max, res, u_start, tol, progress=None,
             max_newton=30, shift=0.5, coarse_points=None, source=None, max_ptc=60) -> Solution:
    """One steady solve on grids built from ``theta`` (S, 2) and ``drift`` (S, 2); ``u_start``
    is a callable grid_list -> list of ln f (the start on the new grids). ``coarse_points``:
    the two-level preconditioner with the nonlocal Jacobian on that coarse grid
    (``solvers.cartesian_two_level``; only when smaller than ``points``), else the local one.
    ``source``: None or a callable grid_list -> list of (N, N) arrays added to the residual
    (a quadrature defect, ``operators.cartesian_defect``). ``max_ptc``: the most
    pseudo-transient steps of ``newton_krylov``."""
    grids, op, fps = build(scene, drv, theta, drift, points, c_max, res, shift=shift)
    src = None if source is None else source(grids)
    if coarse_points is not None and int(coarse_points) < int(points):
        from .solvers.cartesian_two_level import TwoLevelProblem
        coarse = build(scene, drv, theta, drift, int(coarse_points), c_max, res, shift=shift)
        problem = TwoLevelProblem(scene, grids, op, fps, coarse=coarse, source=src)
    else:
        problem = Problem(scene, grids, op, fps, source=src)
    r = newton_krylov(problem, u_start(grids), tol=tol, max_newton=max_newton,
                      progress=progress, max_ptc=max_ptc)
    mom = [g.moments(ui, m) for g, ui, m in zip(grids, r.u, scene.masses)]
    return Solution(grids, r.u, r, mom)


def maxwellian_start(scene, theta, drift):
    def start(grids):
        return [g.maxwellian_log(scene.densities[i], scene.masses[i], theta[i], drift[i])
                for i, g in enumerate(grids)]
    return start


def transfer_start(sol: Solution):
    def start(grids):
        return [og.log_f(uo, *ng.mesh) for og, uo, ng in zip(sol.grids, sol.u, grids)]
    return start
