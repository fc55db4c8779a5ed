"""The Cartesian solver's result as a dataset: status, per-axis temperatures, drifts, mobility,
a2/a3 with their errors, the 2-D pdf and its marginals, and the self-checks.

``cartesian_dataset`` is longer than 80 lines because it writes every variable with its CF
attributes in one place (a flat list of variables).
"""
from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from .dataset import (STATUS_FAILED, STATUS_NOT_CONVERGED, STATUS_OK, add_reduced_speed_coords,
                      new_dataset, set_status, set_var)
from .grid.cartesian import CartesianGrid

__all__ = ["cartesian_dataset"]


def steady_status(sols, cap, eres, best):
    """(status, messages, edge depth ln(f_edge / f_max)) of a steady state on anisotropic grids:
    not converged where a solve did not converge, the grid edge holds f/f_max > 1e-12
    (``cap(u)``: the grid class's edge level of ln f) or the exact moment identities miss by
    more than 1e-2 (``eres``); failed for a non-finite temperature."""
    msgs = [s.result.message for s in sols if not s.result.converged]
    status = STATUS_OK if all(s.result.converged for s in sols) else STATUS_NOT_CONVERGED
    depth = max(cap(ui) - 1.0 - ui.max() for ui in sols[-1].u)
    if depth > np.log(1e-12):
        status = STATUS_NOT_CONVERGED
        msgs.append(f"the grid edge holds f/f_max = {np.exp(depth):.1e} > 1e-12: increase c_max")
    worst = float(np.max(np.abs(eres)))
    if not np.isfinite(worst) or worst > 1e-2:
        status = STATUS_NOT_CONVERGED
        msgs.append(f"residual of the exact moment identities {worst:.1e} exceeds 1e-2")
    if not np.all(np.isfinite(best["temperature"])):
        status = STATUS_FAILED
        msgs.append("non-finite temperature")
    return status, msgs, depth


def add_axis_scalars(ds, best, err, drv, comment, word):
    """The scalars of an anisotropic steady state with their errors (``comment`` says how the
    errors are made), the forces, the mobilities u_i,k / F_i,k with errors and the bath's
    temperature per axis (``word``: "axis", or "direction" on axisymmetric grids)."""
    ax_attrs = {"temperature_axis": dict(long_name="partial temperature per " + word + " "
                                                   "T_i,k = m_i <(v_k - u_i,k)^2>",
                                         units="1", reference="bath temperature T_b"),
                "drift_velocity": dict(long_name="drift velocity u_i,k = <v_k>", units="1",
                                       reference="sqrt(T_b / reference mass)")}
    for k, v in best.items():
        dims = {0: (), 1: ("species",), 2: ("species", "axis")}[np.ndim(v)]
        set_var(ds, k, dims, v, **ax_attrs.get(k, {}))
        set_var(ds, k + "_error", dims, err[k], comment=comment,
                **{a: b for a, b in ax_attrs.get(k, {}).items() if a != "long_name"})
    F = drv.force
    with np.errstate(invalid="ignore", divide="ignore"):
        mob = np.where(F != 0, best["drift_velocity"] / np.where(F != 0, F, 1.0), np.nan)
        mob_err = np.where(F != 0, err["drift_velocity"] / np.abs(np.where(F != 0, F, 1.0)),
                           np.nan)
    set_var(ds, "force", ("species", "axis"), F, long_name="constant force F_i,k", units="1")
    set_var(ds, "mobility", ("species", "axis"), mob,
            long_name="mobility u_i,k / F_i,k (NaN without force on that axis)", units="1")
    set_var(ds, "mobility_error", ("species", "axis"), mob_err)
    set_var(ds, "bath_axis_temperature", ("axis",), drv.axis_temperatures,
            long_name="bath temperature per " + word + " T_k", units="1",
            reference="bath temperature T_b")


def add_node_grid(ds, scene, fine, axes, long_name):
    """The 2-D node grid of the finest solution ``fine``: coordinates ``node_<a>`` (indices) and
    ``v_<a>`` (species x node, the nodes' velocities) for the two axis names ``axes``, and
    ``f2d`` (species x node_<a0> x node_<a1>) = f_i / n_i at the nodes."""
    a0, a1 = axes
    for k, a in enumerate(axes):
        ds.coords[f"node_{a}"] = (f"node_{a}", np.arange(len(fine.grids[0].axes[k])))
        ds.coords[f"v_{a}"] = (("species", f"node_{a}"), np.array([g.axes[k] for g in fine.grids]))
        ds[f"v_{a}"].attrs = {"long_name": f"velocity v_{a} of the grid node", "units": "1",
                              "reference": "sqrt(T_b / reference mass)"}
    set_var(ds, "f2d", ("species", f"node_{a0}", f"node_{a1}"),
            [np.exp(ui) / n for ui, n in zip(fine.u, scene.densities)], long_name=long_name,
            units="1")


def cartesian_dataset(scene, drv, p, preset, sols, best, err, grid_err, quad_err, mres, eres, calls,
                      wall, parts=None):
    """The dataset of a Cartesian steady state (method "grid", representation "cartesian").
    ``parts``: the error budget's parts {part: {scalar: array}} (the defect pipeline,
    ``anisotropic_defect``) instead of ``grid_err`` and ``quad_err``."""
    from .dataset import COMPONENT_EDGES, SPEED_EDGES

    fine = sols[-1]
    status, msgs, depth = steady_status(sols, CartesianGrid.cap, eres, best)
    ds = new_dataset(scene, "grid")
    add_reduced_speed_coords(ds)
    ds.coords["axis"] = ("axis", ["x", "y"])
    ds["axis"].attrs = {"long_name": "velocity axis", "units": "1"}
    comment = ("sqrt(grid^2 + quadrature^2): grid = change between the two grids, quadrature = "
               "change under refined quadrature") if parts is None else (
        "grid + defect + quadrature + iteration (kinetic.anisotropic_defect): grid = change "
        "between the two grids, defect = twice the effect of the quadrature defect's change "
        "between two grids, quadrature = the accurate quadrature's error (the effect of its "
        "defect against a refined quadrature on 16 x 16), iteration = the next Richardson "
        "correction over 1 - contraction")
    if parts is None:
        parts = {"grid": grid_err, "quadrature": quad_err}
    add_axis_scalars(ds, best, err, drv, comment, "axis")
    set_var(ds, "momentum_residual", ("species", "axis"), mres,
            long_name="relative residual of the exact momentum balance (weak form)")
    set_var(ds, "energy_residual_axis", ("species", "axis"), eres,
            long_name="relative residual of the exact per-axis energy balance (weak form)")
    set_var(ds, "energy_residual", ("species",), np.abs(eres).max(1))
    mass_res = [(g.weight * np.exp(ui).sum() - n) / n
                for g, ui, n in zip(fine.grids, fine.u, scene.densities)]
    set_var(ds, "mass_residual", "species", mass_res)
    pdfs = [g.component_pdfs(ui, m, mo, COMPONENT_EDGES)
            for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses, fine.moments)]
    set_var(ds, "marginal_pdf", ("species", "axis", "w_bin"),
            [[px, py] for px, py in pdfs],
            long_name="pdf of one velocity component (v_k - u_k) / sqrt(T_i,k / m_i)")
    set_var(ds, "component_pdf", ("species", "w_bin"), [0.5 * (px + py) for px, py in pdfs],
            comment="mean of the two axis marginals, each scaled by its own axis temperature")
    set_var(ds, "speed_pdf", ("species", "c_bin"),
            [g.speed_pdf(ui, m, mo, SPEED_EDGES)
             for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses, fine.moments)])
    add_node_grid(ds, scene, fine, ("x", "y"),
                  "velocity distribution f_i(v_x, v_y) / n_i at the grid nodes")
    set_var(ds, "iterations", (), calls, long_name="collision-operator evaluations", units="1")
    set_var(ds, "wall_time", (), wall)
    set_status(ds, status, "; ".join(msgs) if msgs else fine.result.message)
    ds.attrs.update({
        "representation": "cartesian",
        "preset": preset if isinstance(preset, str) else "custom",
        "solver_settings": json.dumps({"points": list(p.points), "sizing_points": p.sizing_points,
                                       "tol": p.tol, "c_max": p.c_max,
                                       "resolution": asdict(p.resolution),
                                       "defect": None if p.defect is None else asdict(p.defect)}),
        "newton_steps": json.dumps([s.result.newton_steps for s in sols]),
        "linear_iterations": json.dumps([s.result.linear_iterations for s in sols]),
        "error_budget": json.dumps({k: {q: np.asarray(v[k]).tolist() for q, v in parts.items()}
                                    for k in best}),
        "tail_depth": float(np.exp(depth)),
    })
    return ds
