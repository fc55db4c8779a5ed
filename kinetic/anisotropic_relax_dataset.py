"""The anisotropic relaxation's dataset: the Cartesian steady schema at the final time
(kinetic.anisotropic_dataset: T_i,k, drifts, a2, a3, pdfs, f2d, the exact-identity residuals,
which are 0 only once steady) plus the ``t`` dimension of the radial relaxation
(kinetic.relax_dataset: temperature_t, temperature_ratio_t, a2_t, a3_t, mass_residual_t,
h_function_t) and per axis: temperature_axis_t, drift_velocity_t, the total momentum
momentum_t and its exact law momentum_law_t (docs/physics.md#anisotropy), f2d_t.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from types import SimpleNamespace

import numpy as np

from .dataset import set_status, set_var
from .relax_dataset import add_time_series

__all__ = ["relax_dataset"]


def _final_state(scene, drv, rate, u, calls, wall):
    from .anisotropic import balance_residuals
    from .anisotropic_dataset import cartesian_dataset
    from .solvers.newton_krylov import NKResult

    mo = [g.moments(ui, m) for g, ui, m in zip(rate.grids, u, scene.masses)]
    sol = SimpleNamespace(grids=rate.grids, u=u, moments=mo,
                          result=NKResult(u, True, np.nan, 0, calls, 0, ""))
    best = {"temperature": np.array([x["temperature"] for x in mo]),
            "temperature_axis": np.array([x["temperature_axis"] for x in mo]),
            "drift_velocity": np.array([x["drift"] for x in mo]),
            "a2": np.array([x["a2"] for x in mo]), "a3": np.array([x["a3"] for x in mo])}
    if scene.n_species >= 2:
        best["temperature_ratio"] = np.array(best["temperature"][0] / best["temperature"][1])
    nan = {k: np.full(np.shape(v), np.nan) for k, v in best.items()}
    mres, eres = balance_residuals(scene, drv, rate.grids, u)
    shim = SimpleNamespace(points=[rate.grids[0].points], sizing_points=0, tol=np.nan,
                           c_max=rate.grids[0].c_max, resolution=rate.op.res, defect=None)
    try:
        return cartesian_dataset(scene, drv, shim, "relax", [sol], best, nan, nan, nan, mres,
                                 eres, calls, wall)
    except (OverflowError, ValueError, FloatingPointError):
        # a failed run whose last state has no finite moments: the time series only
        from .dataset import new_dataset
        ds = new_dataset(scene, "grid")
        ds.coords["axis"] = ("axis", ["x", "y"])
        return ds


def relax_dataset(scene, drv, rate, u, records, stats, status, message, p, preset_name, wall):
    """The dataset (module docstring); ``records`` from kinetic.anisotropic_relax_loop."""
    ds = _final_state(scene, drv, rate, u, stats["evals"], wall)
    add_time_series(ds, scene, records)
    set_var(ds, "temperature_axis_t", ("t", "species", "axis"),
            [r.temperature_axis for r in records], units="1",
            long_name="partial temperature per axis T_i,k (t)", reference="bath temperature T_b")
    set_var(ds, "drift_velocity_t", ("t", "species", "axis"), [r.drift for r in records],
            units="1", long_name="drift velocity u_i,k (t)",
            reference="sqrt(T_b / reference mass)")
    set_var(ds, "a2_t", ("t", "species"), [r.a2 for r in records], long_name="a2 (t)")
    set_var(ds, "a3_t", ("t", "species"), [r.a3 for r in records], long_name="a3 (t)")
    set_var(ds, "mass_residual_t", ("t", "species"), [r.mass_residual for r in records],
            long_name="relative mass residual (t)")
    set_var(ds, "momentum_t", ("t", "axis"), [r.momentum for r in records], units="1",
            long_name="total momentum P_k = sum_i m_i int v_k f_i dv (t)")
    set_var(ds, "momentum_law_t", ("t", "axis"), [r.momentum_law for r in records], units="1",
            long_name="exact total momentum P_inf + (P(0) - P_inf) exp(-beta t) (equal "
                      "frictions; NaN otherwise)")
    set_var(ds, "h_function_t", ("t",), [r.h_function for r in records],
            long_name="H-function sum_i int f_i ln f_i dv (t)")
    set_var(ds, "f2d_t", ("t", "species", "node_x", "node_y"), [r.f for r in records],
            long_name="f_i(v_x, v_y, t) / n_i at the grid nodes", units="1")
    set_status(ds, status, message)
    ds.attrs.update({
        "mode": "relax",
        "representation": "cartesian",
        "frame": "fixed",
        "preset": preset_name if isinstance(preset_name, str) else "custom",
        "relax_stats": json.dumps(stats),
        "momentum_gauge": "total momentum fixed to its exact law" if rate.law is not None
        else "none (unequal frictions)",
        "solver_settings": json.dumps({"points": p.points, "method": p.method, "rtol": p.rtol,
                                       "atol": p.atol, "tail_rtol": p.tail_rtol,
                                       "c_max": p.c_max, "min_step": p.min_step,
                                       "max_rejected": p.max_rejected,
                                       "low_cap": p.low_cap if np.isfinite(p.low_cap)
                                       else "throughout",
                                       "dense_output": bool(p.dense),
                                       "resolution": asdict(p.resolution)}),
    })
    return ds
