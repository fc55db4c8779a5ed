"""Datasets of time-dependent and freely cooling grid results (shared schema, method "grid").

- :func:`add_state_vars`: the variables of one isotropic grid state (the layout of
  the grid solver (kinetic.methods.grid): f(species, node) on the reduced speeds c, tails, pdfs, moments), so that any
  such output can start a later relaxation (``[initial] from = ...``);
- :func:`build_dataset`: a relaxation, with the ``t`` dimension (T_i(t), T_1/T_2(t), a2(t),
  a3(t), zeta_i(t), H(t), mass residual(t), f(t) on the grid) and the state at the final time.
"""
from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np

from . import diagnostics as dg
from .dataset import (
    add_reduced_speed_coords,
    new_dataset,
    set_status,
    set_var,
)


def add_state_vars(ds, scene, grids, u, lam=1.0):
    """f, speed, c, tails, pdfs, temperature, a2, a3, mass residual of the state ``u`` (ln f on
    ``grids`` in the frame scaled by ``lam``: physical speeds = lam x grid speeds)."""
    d = scene.dimension
    if "c_tail" not in ds.coords:
        add_reduced_speed_coords(ds)
    mom = [dg.moments(g, ui, m) for g, ui, m in zip(grids, u, scene.masses)]
    Tg = np.array([m.temperature for m in mom])
    set_var(ds, "temperature", "species", lam ** 2 * Tg)
    if scene.n_species >= 2:
        set_var(ds, "temperature_ratio", (), Tg[0] / Tg[1])
    set_var(ds, "a2", "species", [m.a2 for m in mom])
    set_var(ds, "a3", "species", [m.a3 for m in mom])
    set_var(ds, "mass_residual", "species",
            [(g.weights @ np.exp(ui) - n) / n for g, ui, n in zip(grids, u, scene.densities)])
    N = grids[0].points
    ds.coords["node"] = ("node", np.arange(N))
    ds["node"].attrs = {"long_name": "radial grid node index", "units": "1"}
    scale = np.sqrt(2 * Tg / scene.masses)
    speeds = np.array([g.nodes for g in grids])
    ds.coords["speed"] = (("species", "node"), lam * speeds)
    ds["speed"].attrs = {"long_name": "speed |v| of the grid node", "units": "1",
                         "reference": "sqrt(T_b / reference mass)"}
    ds.coords["c"] = (("species", "node"), speeds / scale[:, None])
    ds["c"].attrs = {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i)", "units": "1"}
    set_var(ds, "f", ("species", "node"),
            [np.exp(ui) * s ** d / n for ui, s, n in zip(u, scale, scene.densities)])
    tails = [dg.tails(g, ui, m, mo) for g, ui, m, mo in zip(grids, u, scene.masses, mom)]
    set_var(ds, "phi", ("species", "c_tail"), [t[0] for t in tails])
    set_var(ds, "tail_exponent", ("species", "c_tail"), [t[1] for t in tails])
    set_var(ds, "overpopulation", ("species", "c_tail"), [t[2] for t in tails])
    set_var(ds, "tail_speed", "species", [t[3] for t in tails])
    set_var(ds, "speed_pdf", ("species", "c_bin"),
            [dg.speed_pdf(g, ui, m, mo) for g, ui, m, mo in zip(grids, u, scene.masses, mom)])
    set_var(ds, "component_pdf", ("species", "w_bin"),
            [dg.component_pdf(g, ui, m, mo) for g, ui, m, mo in zip(grids, u, scene.masses, mom)])
    set_var(ds, "c_max", "species", [g.c_max for g in grids],
            long_name="end of the radial grid in reduced speed of the scale temperature",
            units="1")
    return mom


def add_time_series(ds, scene, records):
    """The ``t`` coordinate of the output times of ``records`` and the partial temperatures
    ``temperature_t`` (t, species) and ``temperature_ratio_t`` (t) (two or more species) of a
    relaxation, radial or Cartesian."""
    ds.coords["t"] = ("t", np.array([r.t for r in records]))
    ds["t"].attrs = {"long_name": "time", "units": "1", "reference": "reduced time unit"}
    T = np.array([r.temperature for r in records])
    set_var(ds, "temperature_t", ("t", "species"), T)
    if scene.n_species >= 2:
        set_var(ds, "temperature_ratio_t", ("t",), T[:, 0] / T[:, 1],
                long_name="temperature ratio T_1/T_2 (t)")


def build_dataset(scene, rate, y, records, stats, status, message, p, preset_name, wall):
    """The relaxation's dataset (see the module docstring)."""
    ds = new_dataset(scene, "grid")
    add_time_series(ds, scene, records)
    set_var(ds, "a2_t", ("t", "species"), [r.a2 for r in records], long_name="a2 (t)")
    set_var(ds, "a3_t", ("t", "species"), [r.a3 for r in records], long_name="a3 (t)")
    set_var(ds, "cooling_rate_t", ("t", "species"), [r.cooling_rate for r in records],
            long_name="collisional cooling rate zeta_i(t)",
            comment="-m_i sum_a W_a v_a^2 Q_i(v_a) / (d n_i T_i), the operator's own moment")
    if rate.comoving:
        set_var(ds, "frame_cooling_rate_t", ("t",), [r.frame_rate for r in records],
                long_name="cooling rate of the mixture zeta(t) = -d ln T / dt of the cooling "
                          "frame (-2 d ln lambda/dt; the rate the temperatures decay with)")
    set_var(ds, "mass_residual_t", ("t", "species"), [r.mass_residual for r in records],
            long_name="relative mass residual (t)")
    set_var(ds, "h_function_t", ("t",), [r.h_function for r in records],
            long_name="H-function sum_i int f_i ln f_i dv (t)")
    ds.coords["node"] = ("node", np.arange(records[0].f.shape[1]))
    set_var(ds, "f_t", ("t", "species", "node"), [r.f for r in records],
            long_name="f_i(c, t) at the grid nodes, unit integral over reduced velocity")
    set_var(ds, "c_t", ("t", "species", "node"), [r.c for r in records],
            long_name="reduced speed of the grid nodes (t) (the grids move when regridded)")
    u = rate.normalised(y)
    lam = float(np.exp(y[-1])) if rate.comoving else 1.0
    add_state_vars(ds, scene, rate.grids, u, lam)
    set_var(ds, "cooling_rate", "species", records[-1].cooling_rate)
    if not rate.comoving:
        coll = dg.collisional_moments(scene, rate.grids, u, p.resolution)
        mom = [dg.moments(g, ui, m) for g, ui, m in zip(rate.grids, u, scene.masses)]
        e_res, f4_res, _ = dg.balance_residuals(scene, mom, coll)
        set_var(ds, "energy_residual", "species", e_res,
                comment="steady-state identity at the final time (0 only once steady)")
        set_var(ds, "fourth_moment_residual", "species", f4_res)
    set_var(ds, "iterations", (), stats["evals"] + stats["diag_evals"],
            long_name="collision-operator evaluations (integration and output)", units="1")
    set_var(ds, "wall_time", (), wall)
    set_status(ds, status, message)
    ds.attrs.update({
        "mode": "relax",
        "preset": preset_name if isinstance(preset_name, str) else "custom",
        "frame": "cooling (comoving)" if rate.comoving else "fixed",
        "relax_stats": json.dumps({k: v for k, v in stats.items()}),
        "final_grids": json.dumps([[g.points, g.thermal_speed, g.c_max] for g in rate.grids]),
        "frame_scale": lam,
        "solver_settings": json.dumps({"points": p.points, "atol": p.atol,
                                       "tail_depth": p.tail_depth,
                                       "regrid_factor": p.regrid_factor,
                                       "resolution": asdict(p.resolution)}),
    })
    return ds
