"""The grid solver's result as a dataset: status policy, scalars with their errors, the
distribution on the grid, tails, pdfs and the self-checks of the finest grid.

Status: 0 when every solve converged, the grids reach the tail depth and the exact moment
identities of a steady state (docs/physics.md#exact-identities) hold to the preset's
``residual_limit`` (the residual its accuracy allows: 1e-2 for quick and draft, 1e-3 for
standard, 1e-4 for fine); 1 otherwise (the message says why and what to do); 2 when a
temperature is not finite.  The residuals also set a floor under the a2, a3 and temperature
error bars (:func:`~.grid_budget.combine`), so a result with status 1 still carries honest bars.
"""
from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from .. import diagnostics as dg
from ..dataset import (STATUS_FAILED, STATUS_NOT_CONVERGED, STATUS_OK, add_reduced_speed_coords,
                       deferred_vars, new_dataset, set_status, set_var)
from .grid_budget import includes
from .grid_pipeline import depth_in_grid_units

__all__ = ["status_of", "to_dataset"]

_NEXT = {"quick": "draft", "draft": "standard", "standard": "fine"}


def status_of(pipe, sols, budget, c_max, e_res, f4_res, preset_name) -> tuple[int, str]:
    """Status and message of a grid result (see the module docstring)."""
    scene, p = pipe.scene, pipe.p
    fine = sols[-1]
    converged = all(s.result.converged for s in sols)
    messages = [s.result.message for s in sols if not s.result.converged]
    reach = [depth_in_grid_units(g, ui, m, p.tail_depth) <= g.c_max * 1.0001
             for g, ui, m in zip(fine.grids, fine.u, scene.masses)]
    status = STATUS_OK if converged else STATUS_NOT_CONVERGED
    if not all(reach):
        status = STATUS_NOT_CONVERGED
        messages.append(f"grid does not reach f/f(0) = {p.tail_depth:g} within c_max = "
                        f"{np.round(c_max, 2).tolist()} (capped at 40 thermal speeds, or fixed): "
                        "the tail beyond is extrapolated")
    worst = float(np.nanmax(np.abs(np.concatenate([e_res, f4_res]))))
    if not np.isfinite(worst) or worst > p.residual_limit:
        status = STATUS_NOT_CONVERGED
        nxt = _NEXT.get(preset_name)
        where = f"preset {preset_name!r}" if preset_name else "these settings"
        todo = (f"the discretisation is too coarse for this scene; use {nxt!r}" if nxt else
                "use a finer grid and quadrature")
        messages.append(f"residual of the exact steady-state moment identities {worst:.1e} "
                        f"exceeds {p.residual_limit:g}, what the accuracy of {where} allows "
                        f"(the a2, a3 and T error bars include it): {todo}")
    if not all(np.isfinite(budget.best["temperature"])):
        status = STATUS_FAILED
        messages.append("non-finite temperature")
    return status, ("; ".join(messages) if messages else fine.result.message)


def _scalar_vars(ds, budget, p, e_res, f4_res) -> dict:
    """Values, their error bars (:func:`~.grid_budget.combine`) and lattice spreads; returns the
    parts of the bars (the ``error_budget`` attribute)."""
    errors, parts = budget.errors(p, e_res, f4_res)
    what = includes(p)
    for k, v in budget.best.items():
        dims = ("species",) if np.ndim(v) else ()
        set_var(ds, k, dims, v)
        set_var(ds, k + "_error", dims, errors[k], comment=what,
                quadrature_error=(("estimated by a chord step (continuation start)" if budget.chord
                                   else "estimated") if p.quadrature_check else
                                  "not estimated: replaced by "
                                  f"{p.unchecked_quadrature:g} x the grid part"))
        if k in budget.stderr:
            set_var(ds, k + "_stderr", dims, budget.stderr[k],
                    comment="spread over randomly shifted angular lattices")
    return parts


def _checks(ds, scene, fine, zeta, e_res, f4_res) -> None:
    set_var(ds, "cooling_rate", "species", zeta,
            comment="from the weak-form v^2 collisional moment of the finest-grid f")
    Tfin = np.array([m.temperature for m in fine.moments])
    zeta_balance = (2 * scene.masses * scene.diffusion - 2 * scene.friction * Tfin) / Tfin
    set_var(ds, "cooling_rate_error", "species", np.abs(zeta - zeta_balance),
            comment="difference to the cooling rate implied by the exact energy balance "
                    "zeta_i T_i = 2 m_i D_i - 2 beta_i T_i")
    set_var(ds, "energy_residual", "species", e_res)
    set_var(ds, "fourth_moment_residual", "species", f4_res)
    mass_res = [(g.weights @ np.exp(ui) - n) / n for g, ui, n in zip(fine.grids, fine.u,
                                                                       scene.densities)]
    set_var(ds, "mass_residual", "species", mass_res)


def _distribution(ds, scene, fine) -> None:
    Nf = fine.grids[0].points
    ds.coords["node"] = ("node", np.arange(Nf))
    ds["node"].attrs = {"long_name": "radial grid node index", "units": "1"}
    speeds = np.array([g.nodes for g in fine.grids])
    Tf = np.array([m.temperature for m in fine.moments])
    scale = np.sqrt(2 * Tf / scene.masses)
    ds.coords["speed"] = (("species", "node"), speeds)
    ds["speed"].attrs = {"long_name": "speed |v| of the grid node", "units": "1",
                         "reference": "sqrt(T_b / reference mass)"}
    ds.coords["c"] = (("species", "node"), speeds / scale[:, None])
    ds["c"].attrs = {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i)", "units": "1"}
    d = scene.dimension
    fc = np.array([np.exp(ui) * s ** d / n for ui, s, n in zip(fine.u, scale, scene.densities)])
    set_var(ds, "f", ("species", "node"), fc)
    each = list(zip(fine.grids, fine.u, scene.masses, fine.moments))
    tails = [dg.tails(g, ui, m, mo) for g, ui, m, mo in each]
    set_var(ds, "phi", ("species", "c_tail"), [t[0] for t in tails])
    set_var(ds, "tail_exponent", ("species", "c_tail"), [t[1] for t in tails])
    set_var(ds, "overpopulation", ("species", "c_tail"), [t[2] for t in tails])
    set_var(ds, "tail_speed", "species", [t[3] for t in tails])
    set_var(ds, "speed_pdf", ("species", "c_bin"), [dg.speed_pdf(*e) for e in each])
    set_var(ds, "component_pdf", ("species", "w_bin"), [dg.component_pdf(*e) for e in each])


def to_dataset(pipe, sols, budget, theta, c_max, closure, preset_name, zeta, e_res, f4_res,
               wall):
    """The dataset of a grid result (method "grid")."""
    scene, p = pipe.scene, pipe.p
    fine = sols[-1]
    status, msg = status_of(pipe, sols, budget, c_max, e_res, f4_res, preset_name)
    ds = new_dataset(scene, "grid")
    with deferred_vars(ds):   # one merge for all variables
        add_reduced_speed_coords(ds)
        parts = _scalar_vars(ds, budget, p, e_res, f4_res)
        _checks(ds, scene, fine, zeta, e_res, f4_res)
        _distribution(ds, scene, fine)
        set_var(ds, "c_max", "species", c_max, long_name="end of the radial grid in reduced speed "
                "of the scale temperature", units="1")
        set_var(ds, "iterations", (), pipe.calls, long_name="collision-operator evaluations",
                units="1")
        set_var(ds, "wall_time", (), wall)
        set_status(ds, status, msg)
    ds.attrs.update({
        "plan": json.dumps(pipe.plan),
        "preset": preset_name or "custom",
        "solver_settings": json.dumps({"points": list(p.points), "sizing_points": p.sizing_points,
                                       "tol": p.tol, "tail_depth": p.tail_depth,
                                       "randomisations": p.randomisations,
                                       "resolution": asdict(p.resolution),
                                       "scale_temperature": theta.tolist(),
                                       "c_max": c_max.tolist()}),
        "closure_temperature": json.dumps(np.asarray(closure.temperature).tolist()),
        "newton_steps": json.dumps([s.result.newton_steps for s in sols]),
        "error_budget": json.dumps(parts),
        "gain_mass_factor_max_deviation": float(max(abs(r - 1.0) for r in fine.op_rho.values())),
    })
    return ds
