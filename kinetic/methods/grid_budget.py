"""Error budget of the grid solver: Richardson extrapolation over the preset's two grids, the
quadrature check, and the spread over randomly shifted angular lattices.

Every scalar X (T_i, a2, a3, T_1/T_2) gets ``X_error = sqrt(grid^2 + quadrature^2)``:
grid = |X(N2) - X(N1)| (conservative for the extrapolated value, the error being fourth order in
the grid step), quadrature = |X(res+) - X(res)| on the coarser grid, the refined solution taken
one Newton step from the converged one (the perturbation is small, so one step gives it to
second order).  docs/numerics.md, "error model".
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..grid.presets import refined
from .grid_pipeline import build

__all__ = ["scalars", "Budget", "error_budget"]


def scalars(scene, sol) -> dict:
    """T_i, a2, a3 per species and T_1/T_2 of one solution."""
    T = np.array([m.temperature for m in sol.moments])
    out = {"temperature": T, "a2": np.array([m.a2 for m in sol.moments]),
           "a3": np.array([m.a3 for m in sol.moments])}
    if scene.n_species >= 2:
        out["temperature_ratio"] = np.array(T[0] / T[1])
    return out


@dataclass
class Budget:
    """Extrapolated values, their errors, the parts of the errors, lattice spreads."""

    best: dict
    error: dict
    parts: dict
    stderr: dict = field(default_factory=dict)


def _richardson(p, scal):
    if len(scal) >= 2:
        r4 = (p.points[-1] / p.points[-2]) ** 4
        best = {k: scal[-1][k] + (scal[-1][k] - scal[-2][k]) / (r4 - 1.0) for k in scal[-1]}
        grid_err = {k: np.abs(scal[-1][k] - scal[-2][k]) for k in best}
    else:
        best = scal[-1]
        grid_err = {k: np.full_like(np.asarray(v, float), np.nan) for k, v in best.items()}
    return best, grid_err


def error_budget(pipe, sols, theta, c_max) -> Budget:
    """The budget of the final solves ``sols`` of a :class:`~.grid_pipeline.Pipeline` run."""
    scene, p = pipe.scene, pipe.p
    res = p.resolution
    scal = [scalars(scene, s) for s in sols]
    best, grid_err = _richardson(p, scal)
    base = sols[0]
    if p.quadrature_check:
        grids, op, fp = build(scene, theta, c_max, p.points[0], refined(res))
        sq_scal = scalars(scene, pipe.solve_on(grids, op, fp, base.u, p.tol, max_newton=1))
        quad_err = {k: np.abs(sq_scal[k] - scal[0][k]) for k in best}
    else:
        quad_err = {k: np.zeros_like(np.asarray(v, float)) for k, v in best.items()}
    err = {k: np.sqrt(grid_err[k] ** 2 + quad_err[k] ** 2) for k in best}
    parts = {k: {"grid": np.asarray(grid_err[k]).tolist(),
                 "quadrature": (np.asarray(quad_err[k]).tolist() if p.quadrature_check
                                else "not estimated (preset without quadrature check)")}
             for k in best}
    stderr = {}
    if p.randomisations > 0:
        rng = np.random.default_rng(p.lattice_seed)
        reps = []
        for _ in range(p.randomisations):
            grids, op, fp = build(scene, theta, c_max, p.points[0], res, shift=float(rng.random()))
            reps.append(scalars(scene, pipe.solve_on(grids, op, fp, base.u, p.tol)))
        reps.append(scal[0])
        for k in best:
            arr = np.array([r[k] for r in reps])
            stderr[k] = arr.std(axis=0, ddof=1) / np.sqrt(len(arr))
    return Budget(best, err, parts, stderr)
