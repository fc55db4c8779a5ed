"""The axisymmetric (d = 3) solver's result as a dataset: the variables of the Cartesian dataset
(``anisotropic_dataset``) with axis = (parallel, perpendicular) and f(v_par, v_perp) on the
nodes.

``axisymmetric_dataset`` is longer than 80 lines because it writes every variable with its CF
attributes in one place (a flat list of variables).
"""
from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from .anisotropic_dataset import add_axis_scalars, add_node_grid, steady_status
from .dataset import (STATUS_NOT_CONVERGED, add_reduced_speed_coords, new_dataset, set_status,
                      set_var)
from .grid.axisymmetric import AxisymmetricGrid

__all__ = ["axisymmetric_dataset"]


def axisymmetric_dataset(scene, drv, p, preset, sols, best, err, grid_err, quad_err, mres, eres,
                         calls, wall):
    """The dataset of an axisymmetric steady state (method "grid", representation
    "axisymmetric"); ``mres`` (S,), ``eres`` (S, 2) from ``axisymmetric.balance_residuals``."""
    from .dataset import COMPONENT_EDGES, SPEED_EDGES

    fine = sols[-1]
    status, msgs, depth = steady_status(sols, AxisymmetricGrid.cap, eres, best)
    if not p.quadrature_check:
        # measured (spheres_3d, a force 0.1 on the light species): quick's bars without the
        # quadrature part missed T_perp by 3.8 errors against the DSMC
        status = max(status, STATUS_NOT_CONVERGED)
        msgs.append("the error bars hold the grid part only: this preset has no quadrature "
                    "check, whose error can exceed them (use the standard preset)")
    ds = new_dataset(scene, "grid")
    add_reduced_speed_coords(ds)
    ds.coords["axis"] = ("axis", ["parallel", "perpendicular"])
    ds["axis"].attrs = {"long_name": "velocity direction (parallel: the z axis; perpendicular: "
                                     "one Cartesian component across it)", "units": "1"}
    comment = ("sqrt(grid^2 + quadrature^2): grid = change between the two grids, quadrature = "
               "change under refined quadrature" if p.quadrature_check else
               "grid = change between the two grids (no quadrature check in this preset)")
    add_axis_scalars(ds, best, err, drv, comment, "direction")
    set_var(ds, "momentum_residual", ("species", "axis"), np.stack([mres, 0 * mres], 1),
            long_name="relative residual of the exact momentum balance (weak form; the "
                      "perpendicular one vanishes by symmetry)")
    set_var(ds, "energy_residual_axis", ("species", "axis"), eres,
            long_name="relative residual of the exact per-direction energy balance (weak form)")
    set_var(ds, "energy_residual", ("species",), np.abs(eres).max(1))
    mass_res = [((g.weight * np.exp(ui)).sum() - n) / n
                for g, ui, n in zip(fine.grids, fine.u, scene.densities)]
    set_var(ds, "mass_residual", "species", mass_res)
    pdfs = [g.component_pdfs(ui, m, mo, COMPONENT_EDGES)
            for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses, fine.moments)]
    set_var(ds, "marginal_pdf", ("species", "axis", "w_bin"), [[a, b] for a, b in pdfs],
            long_name="pdf of one velocity component (v_k - u_k) / sqrt(T_i,k / m_i)")
    set_var(ds, "component_pdf", ("species", "w_bin"),
            [(a + 2.0 * b) / 3.0 for a, b in pdfs],
            comment="mean over the three Cartesian components, each scaled by its own "
                    "temperature")
    set_var(ds, "speed_pdf", ("species", "c_bin"),
            [g.speed_pdf(ui, m, mo, SPEED_EDGES)
             for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses, fine.moments)])
    add_node_grid(ds, scene, fine, ("par", "perp"),
                  "velocity distribution f_i(v_par, v_perp) / n_i at the grid nodes (a 3-D "
                  "density)")
    set_var(ds, "iterations", (), calls, long_name="collision-operator evaluations", units="1")
    set_var(ds, "wall_time", (), wall)
    set_status(ds, status, "; ".join(msgs) if msgs else fine.result.message)
    ds.attrs.update({
        "representation": "axisymmetric",
        "preset": preset if isinstance(preset, str) else "custom",
        "solver_settings": json.dumps({"points": list(p.points), "perp_ratio": p.perp_ratio,
                                       "sizing_points": p.sizing_points, "tol": p.tol,
                                       "c_max": p.c_max, "resolution": asdict(p.resolution)}),
        "newton_steps": json.dumps([s.result.newton_steps for s in sols]),
        "linear_iterations": json.dumps([s.result.linear_iterations for s in sols]),
        "error_budget": json.dumps({k: {"grid": np.asarray(grid_err[k]).tolist(),
                                        "quadrature": np.asarray(quad_err[k]).tolist()}
                                    for k in best}),
        "tail_depth": float(np.exp(depth)),
    })
    return ds
