"""Error bars of the Cartesian relaxation's time series (kinetic.anisotropic_relax): a
companion relaxation on coarser Cartesian grids from the same start, at the same output times,
and the bars of the radial relaxation (kinetic.relax_error, whose construction this reuses),

    X_error(t) = s(t) * (SAFETY * max_{t' >= t} |X(t') - X_c(t')| / s(t') + atol),

for every series X of :data:`SERIES`: T_i(t), T_1/T_2(t), T_i,k(t) per axis (scale |X|),
the drifts u_i,k(t), a2(t), a3(t) (absolute, s = 1); atol the companion's absolute tolerance
(relative to the bulk, kinetic.anisotropic_relax_loop).  The momentum is not among them: the
gauge puts its total on the exact friction law in both runs.

The bar of T_1/T_2 is at least the bars of T_1 and T_2 propagated (:func:`ratio_bound`): the
grid moves both temperatures the same way, so the ratio's companion difference cancels
(paper_default from T_i,k = (0.2, 0.1), (0.4, 0.2), quick: 2.9e-3 off the companion, 4.0e-3 off
28 points; without the propagation the smallest bar / |error| was 0.04).

The companion (:func:`companion_preset`): the main run's settings (quadrature, width,
integrator, tolerances, low cap) on 3/4 of its points (quick: 16 -> 12), at least
:data:`MIN_POINTS`, more where its grids do not hold the start and the end
(kinetic.anisotropic_relax.relax_grids); none when no coarser grid does (the bars are then NaN
with the reason).  It shares the quadrature and the low cap, so the bars hold the grid's error
only.  Measured (tests/benchmarks/cartesian_relax_error.py, against 28 points to t = 3): the
smallest bar / |error| 2.7 (T_i,k), 6.7 (drifts of a drifting start), 9.2 (T_i), 22 (T_1/T_2),
48 (a3), 110 (a2); the companion costs 0.4-0.65 of the relaxation (CPU, one thread).
"""
from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from .relax_error import companion_errors, ratio_bound

__all__ = ["MIN_POINTS", "SERIES", "add_errors", "companion_preset", "ratio_bound"]

#: time series with a bar -> their scale (kinetic.relax_error.series_errors)
SERIES = {"temperature_t": "self", "temperature_ratio_t": "self", "temperature_axis_t": "self",
          "drift_velocity_t": None, "a2_t": None, "a3_t": None}

#: the fewest points per axis of a companion grid (the coarsest the relaxation is tested on)
MIN_POINTS = 12


def companion_preset(p, fits=None):
    """The coarser CartesianRelaxPreset whose difference makes the bars of ``p``: the fewest
    points from 3/4 of its own (at least :data:`MIN_POINTS`) whose grids hold the start and
    the end (``fits(preset)``, default always), or None when no coarser one does."""
    for points in range(max(MIN_POINTS, round(3 * p.points / 4)), int(p.points)):
        cp = replace(p, points=points)
        if fits is None or fits(cp):
            return cp
    return None


def _why_none(points):
    if points <= MIN_POINTS:
        return None                     # kinetic.relax_error's: no coarser grid than points
    span = f"{MIN_POINTS}" if points == MIN_POINTS + 1 else f"{MIN_POINTS} to {points - 1}"
    return f"not estimated: no grid of {span} points holds the start and the end"


def add_errors(ds, scene, p, initial, run, fits=None):
    """Run the companion of ``p`` with ``run(scene, t_end, times, preset, initial)`` (kinetic.
    anisotropic_relax.relax without bars) to the last output time of ``ds`` and add the
    ``*_error`` variables to ``ds`` (NaN, with the reason, where there is no companion or a run
    did not finish); ``fits``: as for :func:`companion_preset`.  The attribute
    ``error_companion`` holds the companion's settings and cost (``cpu_fraction``: its CPU
    time over the relaxation's)."""
    cp = companion_preset(p, fits)
    main_cpu = json.loads(ds.attrs.get("relax_stats", "{}")).get("cpu_time")

    def settings(cp, comp, cpu):
        out = {"method": cp.method, "rtol": cp.rtol, "c_max": cp.c_max,
               "low_cap": "throughout" if cp.low_cap == float("inf") else cp.low_cap,
               "message": comp.attrs.get("message", "")}
        if main_cpu:
            out["cpu_fraction"] = cpu / main_cpu
        return out

    companion_errors(ds, cp, p.points, lambda t: run(scene, float(t[-1]), t, cp, initial),
                     series=SERIES, source="kinetic.anisotropic_relax_error",
                     settings=settings, why_none=_why_none(p.points))
    ratio_bound(ds)
    return ds
