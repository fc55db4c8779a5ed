"""Relaxation in time of the homogeneous Boltzmann-Fokker-Planck mixture on radial grids.

    d f_i/dt = sum_j J_ij[f_i, f_j] + beta_i div_v(v f_i) + D_i lap_v f_i      (docs/physics.md#collision-integral and docs/physics.md#heat-bath and docs/physics.md#cooling-state)

    relax(scene, t_end, output_times=None, preset="standard", progress=None, initial=None)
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
Jacobian, driven step by step. Output times are interpolated with its dense output. When a
species' temperature leaves a factor ``regrid_factor`` of its grid's scale temperature, or its
tail no longer reaches f/f(0) = ``tail_depth`` inside the grid, the state is moved to a new grid
(log-f interpolation, renormalised: mass stays exact) and the integrator restarts there.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import BDF

from . import diagnostics as dg
from .dataset import (
    STATUS_FAILED,
    STATUS_NOT_CONVERGED,
    STATUS_OK,
)
from .grid.radial import RadialGrid
from .operators.collision import Resolution
from .grid.presets import PRESETS as STEADY_PRESETS
from .relax_rate import KineticRate, ScalingDrift  # noqa: F401
from .relax_start import Start, start_state

__all__ = ["PRESETS", "KineticRate", "RelaxPreset", "ScalingDrift", "progress_printer", "relax"]


@dataclass(frozen=True)
class RelaxPreset:
    """Grid points per species, quadrature, integrator tolerance (absolute, on ln f), regridding."""

    points: int = 48
    resolution: Resolution = Resolution()
    atol: float = 1e-7
    tail_depth: float = 1e-22
    regrid_factor: float = 2.0
    c_min: float = 6.0
    weight_floor: float = 1e-12
    atol_cap: float = 0.1


PRESETS = {name: RelaxPreset(points=p.points[-1], resolution=p.resolution, atol=atol,
                             tail_depth=p.tail_depth)
           for (name, p), atol in zip(STEADY_PRESETS.items(), (1e-5, 1e-6, 1e-7, 1e-8))}
"""Relaxation presets: the finer grid and the quadrature of the steady solver's preset of the same
name (kinetic.grid.presets.PRESETS), and the integrator's absolute tolerance on ln f."""


def _grids(scene, theta, c_max, points):
    return [RadialGrid(scene.dimension, points, float(np.sqrt(2 * theta[i] / scene.masses[i])),
                       float(c_max[i])) for i in range(scene.n_species)]


def _c_max(c_depth, p: RelaxPreset):
    return np.clip(1.2 * np.asarray(c_depth, float), p.c_min, 40.0)


@dataclass
class _Record:
    t: float
    temperature: np.ndarray
    a2: np.ndarray
    a3: np.ndarray
    cooling_rate: np.ndarray
    mass_residual: np.ndarray
    h_function: float
    f: np.ndarray          # (S, N) reduced f_i(c), unit integral over reduced velocity
    c: np.ndarray          # (S, N) reduced speeds of the nodes
    frame_rate: float      # cooling frame: zeta = -2 d ln(lambda)/dt (nan with a bath)


def _record(scene, rate: KineticRate, y, t) -> _Record:
    """Observables of the state y at time t (one extra operator evaluation for the rates)."""
    d = scene.dimension
    u = rate.normalised(y)
    ell = float(y[-1]) if rate.comoving else 0.0
    lam = np.exp(ell)
    rhs = rate.evaluate(y)[0]
    rate.evals -= 1                       # counted as an output evaluation
    Q = rate.Q
    frame = -2.0 * float(rhs[-1]) if rate.comoving else np.nan
    mom = [dg.moments(g, ui, m) for g, ui, m in zip(rate.grids, u, scene.masses)]
    Tg = np.array([mo.temperature for mo in mom])
    zeta = np.array([-lam * w @ q / (d * n * T) for w, q, n, T
                     in zip(rate.wE, Q, rate.n, Tg)])
    mass = np.array([(g.weights @ np.exp(ui) - n) / n for g, ui, n in zip(rate.grids, u, rate.n)])
    H = float(sum(g.weights @ (np.exp(ui) * ui) for g, ui in zip(rate.grids, u))
              - d * ell * rate.n.sum())
    s = np.sqrt(2 * Tg / scene.masses)
    fc = np.array([np.exp(ui) * si ** d / n for ui, si, n in zip(u, s, rate.n)])
    cc = np.array([g.nodes / si for g, si in zip(rate.grids, s)])
    return _Record(t, lam ** 2 * Tg, np.array([mo.a2 for mo in mom]),
                   np.array([mo.a3 for mo in mom]), zeta, mass, H, fc, cc, frame)


def _regrid_reason(scene, rate, y, theta, c_max, p: RelaxPreset):
    """Why the state should move to new grids (None if it need not)."""
    u = rate.normalised(y)
    for i, (g, ui) in enumerate(zip(rate.grids, u)):
        T = dg.moments(g, ui, scene.masses[i]).temperature
        if not (theta[i] / p.regrid_factor < T < theta[i] * p.regrid_factor):
            return f"species {i}: T = {T:.4g} left the grid's scale {theta[i]:.4g}"
        reach = dg.depth_speed(g, ui, scene.masses[i], theta[i], p.tail_depth)
        if (reach > c_max[i] * 1.0001 or ui[-1] > ui[-2] + 0.5) and c_max[i] < 40.0:
            return f"species {i}: tail beyond the grid end"
    return None


def _regrid(scene, rate, y, p: RelaxPreset):
    """New grids scaled to the current temperatures and tails; the state moved onto them."""
    u = rate.normalised(y)
    theta = np.array([dg.moments(g, ui, m).temperature
                      for g, ui, m in zip(rate.grids, u, scene.masses)])
    reach = [dg.depth_speed(g, ui, m, t, p.tail_depth)
             for g, ui, m, t in zip(rate.grids, u, scene.masses, theta)]
    # as the steady solver sizes its grids (1.05 x the depth speed), so that a relaxation
    # that ends at a steady state ends on grids like the steady solver's
    c_max = np.clip(1.05 * np.asarray(reach, float), p.c_min, 40.0)
    grids = _grids(scene, theta, c_max, p.points)
    y_new = [og.log_f(ui, ng.nodes) for og, ui, ng in zip(rate.grids, u, grids)]
    if rate.comoving:
        y_new.append(np.array([y[-1]]))
    return grids, theta, c_max, np.concatenate(y_new)


# ------------------------------------------------------------------ integration
def _atol(scene, rate, y, p: RelaxPreset):
    """Absolute tolerance per unknown: ``p.atol`` on ln f where a node matters for the moments
    up to v^6, looser in proportion where it does not,

        atol_a = min(atol / max(w_a / max_b w_b, weight_floor), atol_cap),
        w_a = W_a f_a (1 + c_a^6),

    (c the node's reduced speed). In ln f a node whose f is filled from far below (the tail of
    a cold species next to a hot one) changes by many e-folds in the first instants; judged at
    the bulk's tolerance it would force steps of 1e-25 time units. Its error still enters with
    its weight, so the moments keep the tolerance."""
    out = []
    for g, ui, m in zip(rate.grids, rate.normalised(y), scene.masses):
        f = np.exp(ui)
        c2 = m * g.nodes ** 2 / (2.0 * max(m * (g.weights @ (f * g.nodes ** 2))
                                           / (scene.dimension * (g.weights @ f)), 1e-300))
        w = g.weights * f * (1.0 + c2 ** 3)
        out.append(np.minimum(p.atol / np.maximum(w / w.max(), p.weight_floor), p.atol_cap))
    if rate.comoving:
        out.append(np.array([p.atol]))
    return np.concatenate(out)


def _check_args(scene, t_end, output_times, preset):
    if scene.spatial:
        raise ValueError("relax: spatial scenes need positions (DSMC only)")
    if scene.anisotropic:
        raise ValueError("relax: anisotropic scenes (axis temperatures, forces, drifts) need "
                         "more than the radial grids")
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r}: need a positive finite time")
    if isinstance(preset, RelaxPreset):
        p = preset
    elif preset in PRESETS:
        p = PRESETS[preset]
    else:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    if output_times is None:
        out = np.linspace(0.0, float(t_end), 101)
    else:
        out = np.unique(np.asarray(output_times, float).ravel())
        if out.size == 0 or out[0] < 0 or out[-1] > t_end or not np.all(np.isfinite(out)):
            raise ValueError(f"output_times: need finite times in [0, t_end = {t_end:g}]")
    if scene.bath.driven and np.any(np.asarray(scene.diffusion) <= 0):
        raise ValueError("relax: every species needs a positive bath noise, or bath.recipe = "
                         "'none' (free cooling)")
    return p, out


def relax(scene, t_end, output_times=None, preset="standard", progress=None, initial=None,
          steady_tol=None):
    """Relax ``scene`` from its initial state to time ``t_end``; returns the dataset.

    ``initial``: overrides ``scene.initial`` (a kinetic.scene.Initial, a sequence of T_i, an
    output file or dataset); default the bath temperature. ``output_times``: sorted times in
    [0, t_end] (default 101 equally spaced). ``preset``: a name of :data:`PRESETS` or a
    RelaxPreset. ``progress``: callable(t, t_end, temperatures) after every step.
    ``steady_tol``: stop early once max_i |d ln f_i/dt| / nu_i < steady_tol (the steady solver's
    residual measure). Ctrl-C returns what was computed, with status 1.
    """
    from threadpoolctl import threadpool_limits

    p, out_times = _check_args(scene, float(t_end), output_times, preset)
    with threadpool_limits(limits=1, user_api="blas"):
        return _relax(scene, float(t_end), out_times, p, preset, progress, initial, steady_tol)


def _reach(scene, start: Start):
    """Reduced speed each species' grid must reach at the start: its own depth speed, or the
    largest velocity kick (1 + alpha_ij) mu_ji v_j a partner j at its depth speed v_j gives it
    in one collision, whichever is larger (a cold species next to a hot one gets its tail from
    those kicks within the first collisions; a grid ending before them would end in a rising
    tail)."""
    m = scene.masses
    v_th = np.sqrt(2 * start.temperature / m)
    v_depth = start.depth_speed * v_th
    mu_ji = m[None, :] / (m[:, None] + m[None, :])
    kick = ((1.0 + scene.restitution) * mu_ji * v_depth[None, :]).max(axis=1)
    return np.maximum(v_depth, kick) / v_th


def _initial_y(scene, start: Start, p: RelaxPreset, comoving: bool):
    lam2 = float(start.temperature @ scene.concentrations / scene.bath_temperature) \
        if comoving else 1.0
    theta = start.temperature / lam2
    c_max = _c_max(_reach(scene, start), p)
    grids = _grids(scene, theta, c_max, p.points)
    lam = np.sqrt(lam2)
    if start.grids is not None and not comoving and all(g.points == p.points
                                                        for g in start.grids):
        # the grids of the file (e.g. a steady solution): no interpolation at all
        theta = np.array([m * g.thermal_speed ** 2 / 2 for m, g in zip(scene.masses,
                                                                       start.grids)])
        return (list(start.grids), theta, np.array([g.c_max for g in start.grids]),
                np.concatenate(start.u))
    y = []
    for fn, g in zip(start.log_f, grids):
        ui = fn(lam * g.nodes)
        # the start's tail below f(0) x tail_depth (the depth the grids resolve) is raised to
        # that floor: in ln f the collisions would otherwise fill it from e.g. 1e-80 in a
        # log-singular transient that only extremely small steps resolve
        y.append(np.maximum(ui, fn(np.zeros(1))[0] + np.log(p.tail_depth)))
    if comoving:
        y.append(np.array([np.log(lam)]))
    return grids, theta, c_max, np.concatenate(y)


def _relax(scene, t_end, out_times, p, preset_name, progress, initial, steady_tol):
    t_wall = time.perf_counter()
    comoving = not scene.bath.driven
    start = start_state(scene, initial, p.tail_depth)
    grids, theta, c_max, y = _initial_y(scene, start, p, comoving)
    rate = KineticRate(scene, grids, p.resolution, comoving)
    records, stats = [], {"steps": 0, "evals": 0, "jacs": 0, "regrids": 0, "diag_evals": 0,
                          "regrid_log": []}
    t, h, k_out = 0.0, None, 0
    status, message = STATUS_OK, ""

    def take(rt, yt, tt):
        records.append(_record(scene, rt, yt, tt))
        stats["diag_evals"] += 1

    try:
        if out_times[0] == 0.0:
            take(rate, y, 0.0)
            k_out = 1
        while t < t_end:
            atol = _atol(scene, rate, y, p)
            if h is None:   # scipy's first-step estimate underflows with rates of 1e40
                h = min(0.01 * t_end, 0.1 * float(np.min(atol / (np.abs(rate(t, y)) + 1e-300))))
            solver = BDF(rate, t, y, t_end, rtol=1e-12, atol=atol, jac=rate.jac,
                         first_step=min(h, t_end - t), vectorized=False)
            reason, done_early, seg_steps = None, False, 0
            while solver.status == "running":
                y_old, t_old = solver.y.copy(), solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise RuntimeError(msg or "step failed")
                stats["steps"] += 1
                t, y, h = solver.t, solver.y, solver.step_size
                if k_out < out_times.size and out_times[k_out] <= t:
                    dense = solver.dense_output()
                    while k_out < out_times.size and out_times[k_out] <= t:
                        take(rate, dense(out_times[k_out]), float(out_times[k_out]))
                        k_out += 1
                if progress is not None:
                    progress(t, t_end, records[-1].temperature if records else start.temperature)
                if steady_tol is not None and rate.nu is not None:
                    dy = rate.split((y - y_old) / (t - t_old))
                    if max(np.max(np.abs(a) / b) for a, b in zip(dy, rate.nu)) < steady_tol:
                        done_early = True
                        break
                seg_steps += 1
                # at least 3 steps on a grid (a flat floor-level tail must not thrash)
                reason = (_regrid_reason(scene, rate, y, theta, c_max, p) if seg_steps >= 3
                          else None)
                if reason is not None:
                    break
                solver.atol = _atol(scene, rate, y, p)
            stats["evals"] += rate.evals
            stats["jacs"] += rate.jacs
            rate.evals = rate.jacs = 0
            if done_early:
                message = f"steady: max |d ln f/dt| / nu < {steady_tol:g} at t = {t:.6g}"
                break
            if reason is not None and t < t_end:
                grids, theta, c_max, y = _regrid(scene, rate, y, p)
                rate = KineticRate(scene, grids, p.resolution, comoving)
                stats["regrids"] += 1
                stats["regrid_log"].append([float(t), reason])
        if not records or records[-1].t < t:
            take(rate, y, float(t))
    except KeyboardInterrupt:
        status, message = STATUS_NOT_CONVERGED, f"interrupted at t = {t:.6g} of {t_end:g}"
        if not records or records[-1].t < t:
            take(rate, y, float(t))
    except (RuntimeError, np.linalg.LinAlgError, FloatingPointError) as exc:
        status, message = STATUS_FAILED, f"integration failed at t = {t:.6g}: {exc}"
        if not records:
            take(rate, y, float(t))
    stats["evals"] += rate.evals
    stats["jacs"] += rate.jacs
    if not message:
        message = f"reached t = {t:.6g}"
    from .relax_dataset import build_dataset
    return build_dataset(scene, rate, y, records, stats, status, message, p, preset_name,
                         time.perf_counter() - t_wall)


def progress_printer(stream=sys.stderr):
    """A ``progress`` callable that shows t and T_i on one terminal line."""
    def show(t, t_end, T):
        stream.write(f"\r  relax: t = {t:.4g} / {t_end:g}, T = "
                     f"{np.array2string(np.asarray(T), precision=5)}   ")
        stream.flush()
    return show
