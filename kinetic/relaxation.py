"""Relaxation in time of the homogeneous Boltzmann-Fokker-Planck mixture on radial grids.

    d f_i/dt = sum_j J_ij[f_i, f_j] + beta_i div_v(v f_i) + D_i lap_v f_i      (docs/physics.md#collision-integral and docs/physics.md#heat-bath and docs/physics.md#cooling-state)

    relax(scene, t_end, output_times=None, preset="standard", progress=None, initial=None,
          steady_tol=None, errors=True)
        -> xarray.Dataset (shared schema, method "grid", attribute mode = "relax")

Unknowns: y_i = ln f_i at the nodes of each species' radial grid (kinetic.grid.radial), so f > 0
always. The physical distribution is the *normalised* exponential

    f_i = n_i exp(y_i) / sum_a W_a exp(y_{i,a})          (W_a the grid's weights),

so sum_a W_a f_i = n_i holds to round-off at every evaluation and every step whatever the
integrator does (the additive constant of y_i is a gauge: the rate does not depend on it and
the exact Jacobian annihilates it). The rate is dy_i/dt = G_i(f) / f_i with G_i the collision
operator (kinetic.operators.collision) plus the bath (kinetic.operators.fokker_planck), and its
exact Jacobian follows from theirs (d/dy = d/du' (I - 1 w^T), w = W f / n).

Undriven scenes (``bath.recipe = "none"``) are integrated in the frame that cools with the gas
(docs/physics.md#cooling-state): f_i(v, t) = lambda(t)^(-d) phi_i(v / lambda), ell = ln lambda one more unknown,

    d phi_i/dt = lambda J_i[phi] + (d ell/dt) div_c(c phi_i),
    d ell/dt   = -lambda sum_i m_i <c^2, J_i[phi]> / sum_i m_i <c^2, div_c(c phi_i)>,

(hard spheres: J[f] = lambda^(1-d) J[phi] at c = v / lambda), which keeps the discrete energy
of phi fixed. The scaling term is the Fokker-Planck drift with friction d ell/dt and no
diffusion (:class:`ScalingDrift`). T_i(t) = lambda^2 T_i[phi], zeta(t) = -2 d ell/dt: Haff's
law and the freely cooling state come out without the grid ever losing the gas.

Integrator: scipy.integrate.BDF (variable order 1-5, adaptive, error-controlled) with the exact
Jacobian and a Newton iteration that may stop after one correction (kinetic.relax_bdf), driven
step by step (kinetic.relax_loop); in the cooling frame, while f is the unknown at the filling
nodes, Newton's linear systems are solved scaled by f there (kinetic.relax_vars.MixedRate.lu_scale:
unscaled, the dense ln lambda row and column left rounding errors far above the tolerance of
nodes with f ~ 1e-25 and a two-temperature mixture stalled). Output times are interpolated with its dense
output. In the first collision times the filling nodes carry f instead of ln f
(kinetic.relax_vars); a driven relaxation ends with its linearisation about the steady state
once the remainder is below the tolerance (kinetic.relax_tail). When a species' temperature
leaves a factor ``regrid_factor`` of its grid's scale temperature, or its tail no longer reaches
f/f(0) = ``tail_depth`` inside the grid, the state is moved to a new grid (log-f interpolation,
renormalised: mass stays exact) and the integrator restarts there.

Error bars: every time series (T_i(t), T_1/T_2(t), a2(t), a3(t), cooling rates) gets
``<name>_error`` from a companion relaxation on a coarser grid at the same output times
(kinetic.relax_error); the state at the final time has no steady error budget.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from .grid.presets import PRESETS as STEADY_PRESETS
from .operators.collision import Resolution
from .relax_rate import KineticRate, ScalingDrift
from .relax_state import _initial_y  # noqa: F401  (tests)

__all__ = ["PRESETS", "KineticRate", "RelaxPreset", "ScalingDrift", "check_times", "progress_printer",
           "relax"]


@dataclass(frozen=True)
class RelaxPreset:
    """Grid points per species, quadrature, integrator tolerance (absolute, on ln f), regridding;
    ``fill_time``: the filling phase's length in collision times 1 / min nu (kinetic.relax_vars);
    ``tail_threshold``: max |d ln f/dt| / nu at which the linear tail is first tried
    (kinetic.relax_tail; 0: never); ``tail_resize``: the linear tail moves to grids sized by its
    steady state, as the steady solver sizes them (kinetic.relax_loop._tail_on_steady_grids)."""

    points: int = 48
    resolution: Resolution = Resolution()
    atol: float = 1e-7
    tail_depth: float = 1e-22
    regrid_factor: float = 2.0
    c_min: float = 6.0
    weight_floor: float = 1e-12
    atol_cap: float = 0.1
    fill_time: float = 2.0
    tail_threshold: float = 0.05
    tail_resize: bool = True


PRESETS = {name: RelaxPreset(points=p.points[-1], resolution=p.resolution, atol=atol,
                             tail_depth=p.tail_depth)
           for (name, p), atol in zip(STEADY_PRESETS.items(), (1e-5, 1e-5, 1e-5, 1e-8))}
"""Relaxation presets: the finer grid and the quadrature of the steady solver's preset of the same
name (kinetic.grid.presets.PRESETS), and the integrator's absolute tolerance on ln f.

The tolerance is set by what the grids deliver (tests/benchmarks/relax_tolerance.py, paper_default
from T_i = (3, 0.2) against the fine preset at atol 1e-9): at standard, T_i(t) deviates by up to
2.4e-3 for t < 1, 1.6e-3 for 1 <= t < 5 and 5e-5-9e-5 later whether atol is 1e-7, 1e-6 or 1e-5
(the grids' and the quadrature's error, and the regrids' jumps of up to 4.6e-4), and atol 1e-5
takes 147 steps instead of 313 (10.4 instead of 19.8 s CPU to t = 30); 1e-4 is worse late
(3.9e-4). Draft has the same grid as standard at a coarser quadrature; fine is not measured
against anything finer and keeps 1e-8."""


def check_times(t_end, output_times) -> np.ndarray:
    """The output times of a relaxation to ``t_end`` (sorted, unique; default 101 equally
    spaced from 0); ValueError for a non-positive or infinite ``t_end`` or times outside
    [0, t_end]."""
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r}: need a positive finite time")
    if output_times is None:
        return np.linspace(0.0, float(t_end), 101)
    out = np.unique(np.asarray(output_times, float).ravel())
    if out.size == 0 or out[0] < 0 or out[-1] > t_end or not np.all(np.isfinite(out)):
        raise ValueError(f"output_times: need finite times in [0, t_end = {t_end:g}]")
    return out


def _check_args(scene, t_end, output_times, preset):
    if scene.spatial:
        raise ValueError("relax: spatial scenes need positions (DSMC only)")
    if scene.anisotropic:
        raise ValueError("relax: anisotropic scenes (axis temperatures, forces, drifts) need "
                         "more than the radial grids")
    out = check_times(t_end, output_times)
    if isinstance(preset, RelaxPreset):
        p = preset
    elif preset in PRESETS:
        p = PRESETS[preset]
    else:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    if scene.bath.driven and np.any(np.asarray(scene.diffusion) <= 0):
        raise ValueError("relax: every species needs a positive bath noise, or bath.recipe = "
                         "'none' (free cooling)")
    return p, out


def relax(scene, t_end, output_times=None, preset="standard", progress=None, initial=None,
          steady_tol=None, errors=True):
    """Relax ``scene`` from its initial state to time ``t_end``; returns the dataset.

    ``initial``: overrides ``scene.initial`` (a kinetic.scene.Initial, a sequence of T_i, an
    output file or dataset); default the bath temperature. ``output_times``: sorted times in
    [0, t_end] (default 101 equally spaced). ``preset``: a name of :data:`PRESETS` or a
    RelaxPreset. ``progress``: callable(t, t_end, temperatures) after every step.
    ``steady_tol``: stop early once max_i |d ln f_i/dt| / nu_i < steady_tol (the steady solver's
    residual measure). Ctrl-C returns what was computed, with status 1. ``errors``: the
    ``*_error`` variables of the time series from a companion relaxation on a coarser grid
    (kinetic.relax_error; paper_default at standard: 0.37 of the relaxation, 5 steady solves).
    """
    from threadpoolctl import threadpool_limits

    from .relax_error import add_errors
    from .relax_loop import integrate

    p, out_times = _check_args(scene, float(t_end), output_times, preset)
    with threadpool_limits(limits=1, user_api="blas"):
        ds = integrate(scene, float(t_end), out_times, p, preset, progress, initial, steady_tol)
        if errors:
            add_errors(ds, scene, p, preset, initial, integrate)
    return ds


def progress_printer(stream=sys.stderr):
    """A ``progress`` callable that shows t and T_i on one terminal line."""
    def show(t, t_end, T):
        stream.write(f"\r  relax: t = {t:.4g} / {t_end:g}, T = "
                     f"{np.array2string(np.asarray(T), precision=5)}   ")
        stream.flush()
    return show
