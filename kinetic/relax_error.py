"""Error bars of a relaxation's time series (kinetic.relaxation): a companion relaxation on a
coarser grid, evaluated at the same output times.

For each time-dependent scalar X(t) of :data:`SERIES` (T_i(t), T_1/T_2(t), a2(t), a3(t), the
cooling rates) the dataset gets ``X_error`` on the same dimensions,

    X_error(t) = s(t) * (SAFETY * max_{t' >= t} |X(t') - X_c(t')| / s(t') + atol),

X_c the companion's value, s(t) the quantity's scale (|X(t)| for temperatures and their ratio,
the largest |zeta_j(t)| of the species for the cooling rates, 1 for a2 and a3) and atol the
relaxation's tolerance on ln f (the integrator's part; for the rates atol times the run's
largest |zeta|, also the least scale, as they vanish in equilibrium: an elastic mixture's zeta_i at t = 30 is 8e-9 at
standard, 0 at fine).  At t = 0 only the start's own difference counts for the moments of the
state (no dynamics yet); the rates there are the operator's moments of a far-from-equilibrium
state (paper_default at draft: zeta_1(0) is 0.05 off fine's, 0.002 off the companion's).  The maximum over the later output times is there because
X - X_c crosses zero where the error does not (paper_default from T_i = (3, 0.2) at standard:
a3 of the heavy species at t = 3 differs from the coarser run's by 7e-6, from the fine preset's
by 3.4e-5); a state never gets better resolved than the grid resolves the later states.

The companion (:func:`companion_preset`): standard -> 24 points at draft's quadrature (the
draft preset), draft -> 16 points, quick -> 12 points (each at its own quadrature), fine -> 48
points at standard's quadrature; always the main run's tolerance.  Against the quadrature change
draft -> quick is no check: on paper_default quick is as close to fine as draft (T_i at t = 30:
7e-3 and 6e-3), so draft's companion keeps draft's quadrature.  A custom preset: 2/3 of its
points (at least kinetic.grid.presets.MIN_POINTS), its quadrature; none when it has no more.

SAFETY = 3 (tests/benchmarks/relax_error.py): with it the smallest bar / |error| over every
output time and variable is 1.2 (quick against fine, paper_default, a3), with 2 it is 0.8;
three_species (quick, draft against standard): 2.5.

d = 3 needs more (``python tests/benchmarks/relax_error.py --scenes=spheres_3d
--presets=quick,draft --reference=standard``): with 3, spheres_3d from T = (3, 0.2) had a2 at
0.35-0.38, a3 at 0.54, T_1/T_2 at 0.62-0.68 and zeta_1(0) at 0.15.  In d = 3 the coarse
presets' grid error is not monotone in the points in the transient (T_1/T_2 at t = 0.5 at
draft: 2.2e-2 off standard, of which 1.1e-2 the grid's and 1.1e-2 the quadrature's, while the
16-point companion is 5e-3 off), and the rates at t = 0 carry the quadrature's error alone
(zeta_1(0) at draft 8 % off standard's). So: SAFETY_3D = 10 in d = 3 (:func:`safety_factor`),
the bar of T_1/T_2 at least the propagated bars of T_1 and T_2 (:func:`ratio_bound`; in any
dimension: the grid moves both temperatures the same way and their ratio's companion
difference cancels), and the rates' bar at t = 0 at least the safety factor times their change
under the next finer preset's quadrature (:func:`start_rate_bound`, one operator evaluation).
Measured, smallest bar / |error| (median): spheres_3d against standard, quick 1.27 (a2, t =
0.25), draft 1.15 (a2, t = 1.25); held out, a 3-D mixture with masses 1 and 4, diameters 1 and
2 and a restitution matrix [[0.9, 0.8], [0.8, 0.7]], quick 4.7, draft 1.05 (a3, t = 0.25).
Companions whose quadrature is coarser or finer than the main run's were tried in d = 3 and do
not cover (draft with a 16-point companion at quick's quadrature: a2 0.39, zeta 0.31; at
standard's: a2 0.33).
"""
from __future__ import annotations

import json
import time
from dataclasses import replace

import numpy as np

from .dataset import STATUS_OK, set_var
from .grid.presets import MIN_POINTS
from .grid.presets import PRESETS as STEADY_PRESETS

__all__ = ["SAFETY", "SERIES", "add_errors", "companion_errors", "companion_preset",
           "series_errors"]

#: factor on the companion's difference (measured, module docstring), d = 2 and d = 3
SAFETY = 3.0
SAFETY_3D = 10.0

#: time series with an error bar -> their scale: "self" (|X|), "species" (max_j |X_j| at
#: each time), None (absolute)
SERIES = {"temperature_t": "self", "temperature_ratio_t": "self", "a2_t": None, "a3_t": None,
          "cooling_rate_t": "species", "frame_cooling_rate_t": "self"}
#: the rates: moments of the operator, not of the state (t = 0 in the maximum; tolerance part
#: relative to the run's largest |rate|)
RATES = ("cooling_rate_t", "frame_cooling_rate_t")

#: named preset -> (points, quadrature's preset) of its companion
COMPANIONS = {"quick": (12, "quick"), "draft": (16, "draft"), "standard": (24, "draft"),
              "fine": (48, "standard")}


def companion_preset(p, name):
    """The coarser relaxation preset whose difference makes the error bars of ``p`` (a
    RelaxPreset; ``name`` its preset name or None), or None when ``p`` has too few points."""
    if isinstance(name, str) and name in COMPANIONS:
        points, quad = COMPANIONS[name]
        return replace(p, points=points, resolution=STEADY_PRESETS[quad].resolution)
    points = max(MIN_POINTS, round(2 * p.points / 3))
    return replace(p, points=points) if points < p.points else None


def _scale(x, kind, floor):
    if kind is None:
        return np.ones_like(x)
    s = np.abs(x)
    if kind == "species" and x.ndim > 1:
        s = np.broadcast_to(s.max(axis=1, keepdims=True), x.shape)
    return np.maximum(s, max(floor, 1e-300))


def series_errors(t, main, comp, atol, safety=SAFETY, series=None):
    """The error bars (module docstring) of the series in ``main`` (name -> array, time
    first) from the companion's ``comp`` at the same times ``t``: name -> array.  ``series``:
    name -> scale kind as :data:`SERIES` (default), e.g. the Cartesian relaxation's
    (kinetic.anisotropic_relax_error)."""
    t = np.asarray(t, float)
    out = {}
    for name, kind in (SERIES if series is None else series).items():
        if name not in main or name not in comp:
            continue
        x, xc = np.asarray(main[name], float), np.asarray(comp[name], float)
        rate = name in RATES
        floor = atol * float(np.max(np.abs(x))) if rate else 0.0
        s = _scale(x, kind, floor)
        g = np.abs(x - xc) / s
        later = g.copy()
        pos = np.ones(t.shape, bool) if rate else t > 0
        later[pos] = np.maximum.accumulate(g[pos][::-1], axis=0)[::-1]
        out[name] = s * safety * later + (floor if rate else atol * s)
    return out


def _nan_errors(ds, why, series=SERIES):
    for name in series:
        if name in ds:
            _set_error(ds, name, np.full(ds[name].shape, np.nan), why)


def _set_error(ds, name, err, comment):
    base = ds[name].attrs
    set_var(ds, f"{name}_error", ds[name].dims, err,
            long_name=f"error estimate of {base.get('long_name', name)}",
            units=base.get("units", "1"), comment=comment,
            **({"reference": base["reference"]} if "reference" in base else {}))


def _on_times(t, tc, x):
    """``x`` (time first) of the companion's times ``tc`` at the times ``t``."""
    if tc.shape == t.shape and np.array_equal(tc, t):
        return x
    flat = x.reshape(len(tc), -1)
    return np.stack([np.interp(t, tc, col) for col in flat.T], axis=1).reshape(
        (len(t),) + x.shape[1:])


def add_errors(ds, scene, p, preset_name, initial, integrate):
    """Run the companion of ``p`` (``integrate``: kinetic.relax_loop.integrate) from the same
    start to the last output time of ``ds`` and add the ``*_error`` variables to ``ds``
    (NaN, with the reason, when there is no companion or a run did not finish); the bar of
    T_1/T_2 at least those of T_1 and T_2 propagated (:func:`ratio_bound`), the rates' bars
    at t = 0 at least the start's quadrature part (:func:`start_rate_bound`)."""
    cp = companion_preset(p, preset_name)
    companion_errors(ds, cp, p.points, lambda t: integrate(
        scene, float(t[-1]), t, cp, "companion", None, initial, None),
        safety=safety_factor(scene))
    ratio_bound(ds)
    start_rate_bound(ds, scene, p, preset_name, initial)
    return ds


def safety_factor(scene) -> float:
    """:data:`SAFETY` in d = 2, :data:`SAFETY_3D` in d = 3 (module docstring)."""
    return SAFETY if scene.dimension == 2 else SAFETY_3D


def ratio_bound(ds):
    """The bar of T_1/T_2 at least the bars of T_1 and T_2 propagated,
    r (e_1 / T_1 + e_2 / T_2); in place (where both bars are finite)."""
    if not {"temperature_ratio_t_error", "temperature_t_error"} <= set(ds.data_vars):
        return
    T, eT = ds["temperature_t"].values, ds["temperature_t_error"].values
    er = ds["temperature_ratio_t_error"]
    prop = np.abs(ds["temperature_ratio_t"].values) * (eT[:, 0] / np.abs(T[:, 0])
                                                      + eT[:, 1] / np.abs(T[:, 1]))
    if np.all(np.isfinite(er.values)) and np.all(np.isfinite(prop)):
        er.values = np.maximum(er.values, prop)
        er.attrs["comment"] += "; at least the bars of T_1 and T_2 propagated"


#: named preset -> the preset whose quadrature checks its start's rates (start_rate_bound)
FINER = {"quick": "draft", "draft": "standard", "standard": "fine"}


def start_rate_bound(ds, scene, p, preset_name, initial):
    """The cooling rates' bars at t = 0 at least SAFETY x the change of the start's rates
    under the next finer preset's quadrature on the same grids (one operator evaluation).
    The companion keeps the quadrature (or coarsens it) and starts from the same state, so it
    does not see this part: spheres_3d from T = (3, 0.2) at draft, zeta_1(0) is 8 % off
    standard's, 0.5 % off the companion's."""
    name = "cooling_rate_t_error"
    if (name not in ds or not isinstance(preset_name, str) or preset_name not in FINER
            or ds["t"].values[0] != 0.0
            or not np.all(np.isfinite(ds[name].values[0]))):
        return
    from .relax_rate import KineticRate
    from .relax_start import start_state
    from .relax_state import _initial_y, _record
    start = start_state(scene, initial, p.tail_depth)
    comoving = not scene.bath.driven
    grids, _, _, y = _initial_y(scene, start, p, comoving)
    zeta = []
    for res in (p.resolution, STEADY_PRESETS[FINER[preset_name]].resolution):
        rate = KineticRate(scene, grids, res, comoving)
        rate.op.cache_bytes = 0             # one evaluation: no gain geometry table
        zeta.append(_record(scene, rate, y, 0.0).cooling_rate)
    part = safety_factor(scene) * np.abs(zeta[1] - zeta[0])
    err = ds[name].values.copy()
    err[0] = np.maximum(err[0], part)
    ds[name].values = err
    ds[name].attrs["comment"] += (f"; at t = 0 at least {safety_factor(scene):g} x the change "
                                  f"of the start's rates under {FINER[preset_name]}'s quadrature")


def companion_errors(ds, cp, points, run, series=SERIES, source="kinetic.relax_error",
                     settings=None, why_none=None, safety=SAFETY):
    """The ``*_error`` variables of ``series`` (name -> scale kind, :data:`SERIES`) in ``ds``
    from the companion preset ``cp`` (None: no coarser grid than ``points``), run by
    ``run(t)`` (the companion's dataset at the output times ``t``); ``source`` names the
    module in the variables' comment, ``settings(cp, comp, cpu)``: more entries of the
    attribute ``error_companion``, ``why_none`` the reason where ``cp`` is None.  Shared by the
    radial relaxation (:func:`add_errors`) and the Cartesian one
    (kinetic.anisotropic_relax_error)."""
    if cp is None:
        _nan_errors(ds, why_none or f"not estimated: no coarser grid than {points} points",
                    series)
        return ds
    if int(ds["status"]) != STATUS_OK:
        _nan_errors(ds, "not estimated: the relaxation did not finish", series)
        return ds
    t = ds["t"].values
    t0, c0 = time.perf_counter(), time.process_time()
    comp = run(t)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    stats = json.loads(comp.attrs["relax_stats"])
    info = {"points": cp.points, "resolution": str(cp.resolution), "atol": cp.atol,
            "status": int(comp["status"]), "steps": stats["steps"],
            "evals": stats["evals"] + stats.get("diag_evals", 0), "wall_time": wall,
            "cpu_time": cpu}
    if settings is not None:
        info.update(settings(cp, comp, cpu))
    ds.attrs["error_companion"] = json.dumps(info)
    ds["wall_time"] = ds["wall_time"].copy(data=float(ds["wall_time"]) + wall)
    if int(comp["status"]) != STATUS_OK:
        _nan_errors(ds, f"not estimated: the companion run failed ({comp.attrs['message']})",
                    series)
        return ds
    tc = comp["t"].values
    main = {n: ds[n].values for n in series if n in ds}
    other = {n: _on_times(t, tc, comp[n].values) for n in series if n in comp}
    how = (f"{safety:g} x the largest later difference from a relaxation on {cp.points} points "
           f"(attribute error_companion) plus the tolerance {cp.atol:g} ({source})")
    for name, err in series_errors(t, main, other, cp.atol, safety, series=series).items():
        _set_error(ds, name, err, how)
    return ds
