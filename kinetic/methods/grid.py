"""Grid solver front: the steady state of a driven homogeneous mixture on radial grids.

    solve(scene, preset="standard", progress=None, **options) -> xarray.Dataset (method "grid")

Pipeline (:mod:`.grid_pipeline`): closure start, sizing pass, final solves on the preset's
two grids; error budget (:mod:`.grid_budget`): Richardson extrapolation, quadrature check,
lattice randomisations; diagnostics of the finest grid and the dataset (:mod:`.grid_output`).
Options: ``points`` (int or tuple), ``tol``, ``tail_depth``, ``randomisations``, ``c_max``
(reduced speed of every grid's end; default sized from the solution), ``max_iterations``,
``lattice_seed`` (of the lattice randomisation), ``start`` (grids, u) in place of the sizing
pass (continuation, e.g. a sweep neighbour's solution rescaled), or any field of
:class:`kinetic.operators.collision.Resolution`.  docs/numerics.md#grid-solver.
"""
from __future__ import annotations

import time

import numpy as np

from .. import diagnostics as dg
from ..closure import closure_temperatures
from ..errors import SolverError
from ..grid.presets import resolve_preset
from ..plan import make_plan
from .grid_budget import error_budget
from .grid_output import to_dataset
from .grid_pipeline import Pipeline, check_scene

__all__ = ["solve", "check_scene"]


def solve(scene, preset="standard", progress=None, **options):
    """Steady state of ``scene`` on radial grids; returns the dataset (method "grid").

    ``progress``: callable(stage: str, step: int, residual: float) or None.  Small dense solves
    run with one BLAS thread (multithreaded OpenBLAS is orders of magnitude slower on them on
    small machines).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _solve(scene, preset, progress, **options)


def _solve(scene, preset, progress, **options):
    t_start = time.perf_counter()
    check_scene(scene)
    c_max_fixed = options.pop("c_max", None)
    start = options.pop("start", None)
    p = resolve_preset(preset, options)
    closure = closure_temperatures(scene)
    if not closure.converged or not np.all(np.isfinite(closure.temperature)):
        raise SolverError(f"the Maxwellian closure found no steady state ({closure.message}); "
                          "the grid solver starts from it")
    pipe = Pipeline(scene, p, progress)
    pipe.plan = make_plan(scene)
    sols, theta, c_max = pipe.run(np.asarray(closure.temperature, float), c_max_fixed,
                                   start)
    budget = error_budget(pipe, sols, theta, c_max)
    fine = sols[-1]
    coll = dg.collisional_moments(scene, fine.grids, fine.u, p.resolution)
    e_res, f4_res, zeta = dg.balance_residuals(scene, fine.moments, coll)
    return to_dataset(pipe, sols, budget, theta, c_max, closure,
                      preset if isinstance(preset, str) else None, zeta, e_res, f4_res,
                      time.perf_counter() - t_start)
