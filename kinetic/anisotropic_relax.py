"""Relaxation in time of anisotropic homogeneous states on Cartesian grids (d = 2).

    relax(scene, t_end, output_times=None, preset="draft", progress=None, initial=None,
          steady_tol=None) -> xarray.Dataset (method "grid", mode "relax",
                                               representation "cartesian")

The time-dependent Boltzmann-Fokker-Planck equation of kinetic.anisotropic_relax_rate (per-axis
bath temperatures, constant forces, docs/physics.md#anisotropy) from the scene's ``[initial]``
state: Maxwellians at T_i (``temperatures``) or at T_i,k per axis (``axis_temperatures``), with
drifts u_i (``drift``), or the f2d of an earlier Cartesian output (``from``); default the bath's
per-axis Maxwellian.

Grids: one fixed Cartesian grid per species for the whole run (no regridding), centred midway
between the start's drift and the steady drift expected from the closure
(``anisotropic.start_state``), scaled per axis to the larger of the start's and the expected
temperature and widened by half the drift change, so that it holds the start and the end. No
slaved ring and no raised tail. The grids (:class:`RelaxGrid`) cap the extrapolation of ln f
beyond them at the lowest boundary value (the steady solver's grids: at the highest), which
keeps the tail-filling transient integrable; the discrete equation is then the steady
solver's up to that cap (``CartesianRelaxPreset.low_cap`` = 0 gives the steady solver's
equation, whose fixed point ``anisotropic.solve_on`` on the same grids finds). The start's tail is the
Maxwellian's own (a tail raised to a flat floor makes the operators' extrapolation beyond the
grid non-decaying: measured, the corner nodes then rise to ln f - ln f_max ~ -7 and T_i grows
fivefold by t = 0.3).

Integrator (kinetic.anisotropic_relax_loop): explicit adaptive Runge-Kutta on f (``DOP853`` by
default, ``RK45``), per-node tolerances, the gauge after every step (mass per species exact,
total momentum on its closed law, kinetic.anisotropic_relax_rate), f > 0 at every stage (a
step whose stage is not positive is rejected). The steps land on the output times;
``steady_tol`` stops once max_i |df_i/dt| / (nu_i f_i) <
steady_tol (the steady solver's residual measure); Ctrl-C returns what was computed (status 1).

Status (paper_default, one thread, CPU): with the grids' own cap (low_cap = 0), T_k = (0.2,
0.1), (0.4, 0.2) at N = 16 with the test quadrature to t = 30: DOP853 63 steps, 1015 operator
calls, 28 s; the end the steady solution of the same grids (T_i,k within 2e-9,
tests/test_cartesian_relax.py); but the steps collapse for the draft preset (N = 32) from that
start, for T_x = 1.6 T_i, T_y = 0.6 T_i at N = 16 (both at t = 0) and for a drifting start
at N = 12 (t = 2.2e-7; the fail-fast checks stop them within 2-70 operator calls, before
them 274 s at N = 32). With the low cap (default): T_x = 1.6 T_i, T_y = 0.6 T_i to t = 3
with the ``quick`` preset 32 steps, 395 calls, 20 s; ``draft-direct`` to t = 1 44 steps,
102 s; ``draft`` to t = 0.3 21 steps, 49 s; the drifting start at N = 12 to t = 0.2 9 steps,
1.1 s. :data:`WORKING_PRESETS`: those run by ``kinetic relax``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .anisotropic import PRESETS as STEADY_PRESETS
from .anisotropic import Driving, driving, start_state
from .grid.cartesian import CartesianGrid
from .operators.cartesian_collision import CartesianResolution
from .relaxation import check_times

__all__ = ["PRESETS", "WORKING_PRESETS", "CartesianRelaxPreset", "relax", "relax_grids"]


@dataclass(frozen=True)
class CartesianRelaxPreset:
    """Grid points per axis and species, quadrature, half-width in thermal speeds; the
    integrator (``method`` of kinetic.anisotropic_relax_loop.METHODS), its relative tolerance
    ``rtol`` and absolute tolerance ``atol`` (relative to the bulk, on the nodes that carry the
    moments) and the relative error ``tail_rtol`` allowed on the far tail; the run fails (status
    2) once a trial step is below ``min_step`` shortest collision times or after
    ``max_rejected`` rejected trial steps in a row (kinetic.anisotropic_relax_loop).
    ``low_cap``: for the first ``low_cap`` shortest collision times (default: throughout) the
    grids cap the extrapolated ln f one e-fold above the lowest value on their boundary ring,
    then above the highest, as the steady solver's grids (:class:`RelaxGrid`; 0: the latter
    throughout, the steady solver's discrete equation). ``dense``: the states at the output
    times from the method's dense output, the steps not landing on them
    (kinetic.anisotropic_relax_loop; off: every output time is a step's end)."""

    points: int = 20
    resolution: CartesianResolution = CartesianResolution()
    c_max: float = 6.5
    method: str = "DOP853"
    rtol: float = 1e-6
    atol: float = 1e-8
    tail_rtol: float = 0.1
    min_step: float = 1e-8
    max_rejected: int = 20
    low_cap: float = float("inf")
    dense: bool = False

    def __post_init__(self):
        from .anisotropic_relax_loop import METHODS
        if self.method not in METHODS:
            raise ValueError(f"method = {self.method!r}: allowed are {', '.join(METHODS)}")
        if not (self.min_step > 0 and self.max_rejected >= 1 and self.low_cap >= 0):
            raise ValueError(f"min_step = {self.min_step!r}, max_rejected = "
                             f"{self.max_rejected!r}, low_cap = {self.low_cap!r}: need a "
                             "positive step, at least 1 and a time >= 0")


PRESETS = {name: CartesianRelaxPreset(points=p.points[0], resolution=p.resolution,
                                      c_max=p.c_max, rtol=rtol, atol=0.01 * rtol, dense=True)
           for (name, p), rtol in zip(STEADY_PRESETS.items(), (1e-5, 1e-6, 1e-7))}
"""The coarser grid and the quadrature of the steady Cartesian preset of the same name
(kinetic.anisotropic.PRESETS), and the integrator's tolerances; the states at the output
times from the method's dense output (quick, README start to t = 3 at 101 output times: 215
operator calls and 10.8 s CPU against 1226 calls and 60.7 s with steps landing on every output
time; T_i,k and a2 within 8.2e-7 relative of that, docs/numerics.md)."""

WORKING_PRESETS = ("quick",)
"""The presets ``kinetic relax`` runs on anisotropic scenes (kinetic.methods.relax_run):
measured to integrate T_x = 1.6 T_i, T_y = 0.6 T_i on paper_default to t = 3 (module
docstring; draft-direct and draft measured to t = 1 and 0.3 only). draft (32 points) runs the
README start to t = 3 (281 calls, 56 s CPU with ``dense``), but not the anisotropic bath's
(1.5, 0.5) default start, which needs 30 points to hold its start and end and whose steps
shrink to 5e-4 at t = 0.94 (docs/numerics.md, Cartesian time relaxation)."""


class RelaxGrid(CartesianGrid):
    """A CartesianGrid whose extrapolation of ln f beyond the grid is capped, while
    ``low_cap`` is on, one e-fold above the *lowest* value on the boundary ring (off:
    CartesianGrid.cap, one e-fold above the highest).

    Why: the gain at the corner and edge nodes takes ln f at points beyond the grid, where the
    interpolant extrapolates. On a square grid the lowest boundary value (a corner's, ~ -2
    c_max^2 for a Maxwellian) lies some 40 e-folds below the highest (an edge's middle), so
    with the grid's own cap an extrapolation that turns non-decaying may rise 40 e-folds above
    the corner. Measured (paper_default, T_x = 1.6 T_i, T_y = 0.6 T_i, N = 16, the test
    quadrature): the first stage of 2e-9 raises the filling edge nodes (|df/dt| / f ~ 7e11 at
    the start) by ~ 1400, the extrapolation beyond them turns upwards and the corners' gain
    jumps to 3.5e28 f; the edge nodes of the other species then have rates changing from 3e2
    f to 1.4e10 f between stages, a Runge-Kutta stage (negative coefficients) is negative, and
    the steps collapse at t = 0. With the low cap the same run reaches t = 1 in 36 steps.
    The low cap changes the discrete equation (Maxwellians are no longer exact beyond the
    edges; its steady state, from T_k = (0.2, 0.1), (0.4, 0.2) at N = 16 to t = 30: 1.2e-4 in
    T_i,k, 2.2e-4 in a2 and 1.9 % in f at nodes above e^-20 f_max off the steady solution of
    the grids' own cap) and is stiffer near steady (that run: 24 steps to t = 10, 700 to
    t = 30, 10301 operator calls, 281 s CPU, against 63 steps to t = 30 with the grids' own
    cap). ``CartesianRelaxPreset.low_cap`` (collision times, default throughout) switches to
    the grids' own cap: after 1 collision time (t = 0.32) the same run takes 60 steps to
    t = 30 (26 s) and ends within 4.6e-10 in T_i,k of that steady solution; but the switch
    is fragile: the steps collapse at the switch after 0.3 collision times from the same start
    at N = 12 and after 3, 10 and 30 collision times from T_x = 1.6 T_i, T_y = 0.6 T_i at
    N = 16 (the test quadrature; with the low cap that run takes 1026 steps, 419 s to 30
    collision times, t = 9.4)."""

    low_cap = True

    def cap(self, u: np.ndarray) -> float:
        if self.low_cap:
            return float(min(u[0].min(), u[-1].min(), u[:, 0].min(), u[:, -1].min())) + 1.0
        return CartesianGrid.cap(u)

    def set_low_cap(self, on: bool) -> None:
        object.__setattr__(self, "low_cap", bool(on))


@dataclass
class Start:
    """Per species: ln f as a callable (x, y) -> values, T_i,k (S, 2) and drift (S, 2)."""

    log_f: list
    axis_temperatures: np.ndarray
    drift: np.ndarray


def _maxwell_start(scene, Tk, drift) -> Start:
    S = scene.n_species
    Tk = np.asarray(Tk, float).reshape(S, 2)
    drift = np.asarray(drift, float).reshape(S, 2)
    if not np.all(np.isfinite(Tk) & (Tk > 0)):
        raise ValueError(f"initial temperatures = {Tk.tolist()}: need positive numbers")
    fns = []
    for i in range(S):
        m, n, T, u = scene.masses[i], scene.densities[i], Tk[i], drift[i]
        fns.append(lambda x, y, m=m, n=n, T=T, u=u: (
            np.log(n) + 0.5 * np.log(m / (2 * np.pi * T[0])) + 0.5 * np.log(m / (2 * np.pi * T[1]))
            - m * (x - u[0]) ** 2 / (2 * T[0]) - m * (y - u[1]) ** 2 / (2 * T[1])))
    return Start(fns, Tk, drift)


def _file_start(scene, ds) -> Start:
    """The final f2d of a Cartesian output (steady or relax)."""
    import xarray as xr
    if not isinstance(ds, xr.Dataset):
        ds = xr.load_dataset(ds)
    if "f2d" not in ds or ds.attrs.get("representation") != "cartesian":
        raise ValueError("initial.from: the file holds no Cartesian f2d(species, node_x, "
                         "node_y) (an anisotropic grid output is needed)")
    if ds.sizes["species"] != scene.n_species:
        raise ValueError(f"initial.from: {ds.sizes['species']} species in the file, "
                         f"{scene.n_species} in the scene")
    fns, Tk, drift = [], [], []
    for i in range(scene.n_species):
        x, y = np.asarray(ds["v_x"][i], float), np.asarray(ds["v_y"][i], float)
        h = (x[1] - x[0], y[1] - y[0])
        N = x.size
        g = CartesianGrid(N, (0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1])),
                          (N * h[0] / 13.0, N * h[1] / 13.0), 6.5)
        u = np.log(np.maximum(np.asarray(ds["f2d"][i], float), 1e-300)) + np.log(
            scene.densities[i])
        fns.append(lambda X, Y, g=g, u=u: g.log_f(u, X, Y))
        mo = g.moments(u, scene.masses[i])
        Tk.append(mo["temperature_axis"])
        drift.append(mo["drift"])
    return Start(fns, np.array(Tk), np.array(drift))


def start_of(scene, initial=None) -> Start:
    """The start from ``initial`` (a kinetic.scene.Initial, a dataset or path) or the scene."""
    from .scene.initial import Initial
    ini = scene.initial if initial is None else initial
    S = scene.n_species
    Tb = getattr(scene.bath, "axis_temperatures", None)
    Tb = np.full(2, float(scene.bath_temperature)) if Tb is None else np.asarray(Tb, float)
    if ini is None:
        return _maxwell_start(scene, np.tile(Tb, (S, 1)), np.zeros((S, 2)))
    if not isinstance(ini, Initial):
        return _file_start(scene, ini)
    if ini.source is not None:
        from pathlib import Path
        return _file_start(scene, Path(ini.source))
    if ini.axis_temperatures is not None:
        Tk = np.asarray(ini.axis_temperatures, float)
    elif ini.temperatures is not None:
        Tk = np.repeat(np.asarray(ini.temperatures, float)[:, None], 2, axis=1)
    else:
        Tk = np.tile(Tb, (S, 1))
    drift = np.zeros((S, 2)) if ini.drift is None else np.asarray(ini.drift, float)
    return _maxwell_start(scene, Tk, drift)


def relax_grids(scene, drv: Driving, start: Start, p: CartesianRelaxPreset):
    """Fixed grids that hold the start and the expected end (module docstring)."""
    if np.any(drv.diffusion > 0):
        theta_end, drift_end = start_state(scene, drv)
    else:                       # collisions only (tests): the start's scales
        theta_end, drift_end = start.axis_temperatures, start.drift
    theta = np.maximum(start.axis_temperatures, theta_end)
    centre = 0.5 * (start.drift + drift_end)
    grids = []
    for i, m in enumerate(scene.masses):
        s = np.sqrt(2 * theta[i] / m) + np.abs(start.drift[i] - drift_end[i]) / (2 * p.c_max)
        grids.append(RelaxGrid(int(p.points), tuple(map(float, centre[i])),
                               tuple(map(float, s)), float(p.c_max)))
        grids[-1].set_low_cap(p.low_cap > 0)
        cold = np.sqrt(2 * np.minimum(start.axis_temperatures[i], theta_end[i]) / m)
        per = cold / grids[-1].h
        if np.min(per) < 0.75:
            raise ValueError(f"relax: species {i + 1}'s start and end differ too much for one "
                             f"fixed grid of {p.points} points per axis ({np.min(per):.2f} nodes "
                             "per thermal speed of the colder state, need 0.75): raise points")
    return grids


def initial_y(grids, start: Start) -> np.ndarray:
    """ln f of the start at the nodes (flattened over the species; mass not yet gauged)."""
    return np.concatenate([fn(*g.mesh).ravel() for g, fn in zip(grids, start.log_f)])


def _preset(preset, overrides=None) -> CartesianRelaxPreset:
    from dataclasses import replace
    if isinstance(preset, CartesianRelaxPreset):
        p = preset
    elif preset in PRESETS:
        p = PRESETS[preset]
    else:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    return replace(p, **(overrides or {}))


def relax(scene, t_end, output_times=None, preset="draft", progress=None, initial=None,
          steady_tol=None, drv: Driving | None = None, errors=False):
    """Relax the anisotropic ``scene`` to ``t_end``; returns the dataset (module docstring).

    ``preset``: a name of :data:`PRESETS` or a CartesianRelaxPreset. ``progress``:
    callable(t, t_end, temperatures) after every step. ``steady_tol``: stop once
    max_i |df_i/dt| / (nu_i f_i) < steady_tol. ``drv``: the bath and forces (default
    ``anisotropic.driving(scene)``; a Driving with zero friction and diffusion gives collisions
    alone, for short runs: the gas then cools off the fixed grid). ``errors``: the ``*_error``
    variables of the time series from a companion relaxation on coarser grids
    (kinetic.anisotropic_relax_error; off by default here, on in ``kinetic relax`` and
    ``kinetic.solve(..., method="relax")``)."""
    from threadpoolctl import threadpool_limits

    from .anisotropic_relax_loop import integrate

    if scene.spatial:
        raise ValueError("relax: spatial scenes need positions (DSMC only)")
    out = check_times(t_end, output_times)
    if drv is None and scene.bath.recipe == "none":
        raise ValueError("relax: bath.recipe = 'none' on the Cartesian grids (anisotropic "
                         "scene): no cooling frame there, the gas would cool off the fixed "
                         "grid; give the scene a bath")
    drv = drv if drv is not None else driving(scene)
    p = _preset(preset)
    t0 = time.perf_counter()
    start = start_of(scene, initial)
    grids = relax_grids(scene, drv, start, p)
    with threadpool_limits(limits=1, user_api="blas"):
        ds = integrate(scene, drv, grids, initial_y(grids, start), float(t_end), out, p,
                       preset, progress, steady_tol, t0)
    if errors:
        from .anisotropic_relax_error import add_errors
        def fits(cp):
            try:
                relax_grids(scene, drv, start, cp)
            except ValueError:
                return False
            return True
        add_errors(ds, scene, p, initial, lambda sc, t1, times, cp, ini: relax(
            sc, t1, output_times=times, preset=cp, initial=ini, drv=drv), fits)
    return ds
