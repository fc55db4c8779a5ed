"""Grid solver front door: steady state of the driven homogeneous Boltzmann mixture.

    solve(scene, preset="standard") -> xarray.Dataset (shared schema, method "grid")

Pipeline (each stage a plain function):
1. Maxwellian closure (milliseconds) -> scale temperatures theta_i for the grids.
2. Sizing pass on a coarse grid: steady state, then every species' grid is rescaled to its
   computed T_i and extended to the speed where f/f(0) reaches the tail depth.
3. Final solves on N and 2N points per species (preset), each started from the previous solution;
   scalars are Richardson-extrapolated (the discretisation error is second order in the grid
   step), and the size of the extrapolation's correction is the reported ``*_error``.
4. Optional extra randomisations of the angular lattice on the coarse final grid: their spread
   is the quadrature part of the error (``*_stderr``).
5. Diagnostics of the finest grid: f, tails, pdfs, and the exact steady-state identities of
   PHYSICS.md section 9 evaluated by an independent weak-form quadrature.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from . import diagnostics as dg
from .closure import closure_temperatures
from .dataset import (STATUS_FAILED, STATUS_NOT_CONVERGED, STATUS_OK, TAIL_C,
                      add_reduced_speed_coords, new_dataset, set_status, set_var, write_dataset)
from .grid.radial import RadialGrid
from .operators.collision import CollisionOperator, Resolution
from .operators.fokker_planck import FokkerPlanck
from .plan import make_plan
from .steady import SteadySolver


class SolverError(ValueError):
    """The grid solver cannot treat this scene (the message says why and what to do)."""


@dataclass(frozen=True)
class Preset:
    """Accuracy preset: grid sizes of the final solves, quadrature sizes, tolerance."""

    points: tuple = (48, 96)
    resolution: Resolution = Resolution()
    tol: float = 1e-10
    sizing_points: int = 32       # 0: no sizing pass (grids sized from the start's tail)
    randomisations: int = 0
    tail_depth: float = 1e-22
    quadrature_check: bool = True  # estimate the quadrature error with a refined rule
    residual_limit: float = 1e-2   # largest accepted |residual| of the exact moment identities


PRESETS = {
    "quick": Preset(points=(12, 16), resolution=Resolution(4, 7.0, 8, 4, 6), tol=1e-8,
                    sizing_points=0, quadrature_check=False),
    "draft": Preset(points=(16, 24), resolution=Resolution(4, 7.0, 12, 4, 6), tol=1e-9,
                    sizing_points=16),
    "standard": Preset(points=(24, 48), resolution=Resolution(4, 7.0, 12, 6, 8), tol=1e-10,
                       sizing_points=24),
    "fine": Preset(points=(48, 96), resolution=Resolution(6, 7.0, 24, 10, 12), tol=1e-11,
                   sizing_points=32),
}
"""Accuracy presets. The discretisation error is fourth order in the grid step (log-f
interpolation, fourth-order differences and weights), so the two grids of a preset give a
Richardson extrapolation X2 + (X2 - X1) / ((N2/N1)^4 - 1), and |X2 - X1| is reported as the
(conservative) grid part of the error. The quadrature part is |X(res+) - X(res)| on the coarser
grid with every quadrature size increased (``refined``)."""


def refined(res: Resolution) -> Resolution:
    """The quadrature used to estimate the quadrature error of ``res``."""
    return Resolution(res.partner + 2, res.partner_range, res.angles + 6, res.impact + 4,
                      res.azimuths + 4)


def _preset(name, overrides) -> Preset:
    if isinstance(name, Preset):
        p = name
    else:
        if name not in PRESETS:
            raise SolverError(f"preset = {name!r}: allowed are {', '.join(PRESETS)}")
        p = PRESETS[name]
    res_keys = {k: overrides.pop(k) for k in list(overrides) if k in Resolution.__dataclass_fields__}
    if res_keys:
        p = replace(p, resolution=replace(p.resolution, **res_keys))
    if "points" in overrides and overrides["points"] is not None:
        pts = overrides.pop("points")
        pts = (int(pts),) if np.isscalar(pts) else tuple(int(x) for x in pts)
        if any(x < 12 for x in pts):
            raise SolverError(f"points = {pts}: each grid needs at least 12 points")
        p = replace(p, points=pts)
    overrides.pop("points", None)
    for k in list(overrides):
        if k in Preset.__dataclass_fields__ and overrides[k] is not None:
            p = replace(p, **{k: overrides.pop(k)})
    if overrides:
        raise SolverError(f"unknown solver option(s): {', '.join(overrides)}")
    return p


def _build(scene, theta, c_max, points, res, shift=0.5):
    S = scene.n_species
    grids = [RadialGrid(scene.dimension, points, float(np.sqrt(2 * theta[i] / scene.masses[i])),
                        float(c_max[i])) for i in range(S)]
    op = CollisionOperator(scene, grids, res, shift=shift)
    fp = [FokkerPlanck(g, scene.friction[i], scene.diffusion[i]) for i, g in enumerate(grids)]
    return grids, op, fp


def initial_guess(scene, grids, theta):
    """Start of the sizing pass: Maxwellians at the closure temperatures ``theta`` in the bulk,
    continued beyond the speed where the slopes match by the large-speed balance of loss and
    bath (PHYSICS.md section 10),

        D u'^2 + beta v u' = nu(v),   u = ln f,   nu(v) ~ sum_j n_j sigma_ij^(d-1) B_1 sqrt(v^2 + <w^2>_j),

    i.e. u' = -(beta v + sqrt(beta^2 v^2 + 4 D nu)) / (2 D): the exp(-A v^(3/2)) tail of white
    noise, bending to the bath Gaussian with friction. A Maxwellian tail is far too thin, and the
    steady tail is reached from it only through a slow front; this start is close everywhere."""
    from .scene import angular_b

    d = scene.dimension
    out = []
    for i, g in enumerate(grids):
        m, T = scene.masses[i], theta[i]
        v = g.nodes
        uM = g.maxwellian_log(scene.densities[i], m, T)
        nu = sum(scene.densities[j] * scene.sigma[i, j] ** (d - 1) * angular_b(1, d)
                 * np.sqrt(v ** 2 + d * theta[j] / scene.masses[j]) for j in range(scene.n_species))
        beta, D = scene.friction[i], scene.diffusion[i]
        slope = -(beta * v + np.sqrt(beta ** 2 * v ** 2 + 4.0 * D * nu)) / (2.0 * D)
        slopeM = -m * v / T
        k = int(np.argmax(slopeM < slope)) if np.any(slopeM < slope) else len(v) - 1
        u = uM.copy()
        if k < len(v) - 1:
            steps = 0.5 * (slope[k:-1] + slope[k + 1:]) * np.diff(v[k:])
            u[k + 1:] = uM[k] + np.cumsum(steps)
        out.append(u)
    return out


def _depth_in_grid_units(grid, u, mass, depth):
    """Speed where f/f(0) reaches ``depth``, in units of the grid's thermal speed."""
    theta = mass * grid.thermal_speed ** 2 / 2.0
    return dg.depth_speed(grid, u, mass, theta, depth)


def _transfer(old_grids, u_old, new_grids):
    return [og.log_f(uo, ng.nodes) for og, uo, ng in zip(old_grids, u_old, new_grids)]


@dataclass
class GridSolution:
    grids: list
    u: list
    result: object
    moments: list
    op_rho: dict


def _solve_on(scene, grids, op, fp, u0, tol, progress=None, picard_steps=0, dt0=None,
              max_newton=40, stall=None):
    solver = SteadySolver(op, fp, grids, scene.densities, progress=progress)
    r = solver.solve(u0, tol=tol, picard_steps=picard_steps, dt0=dt0, max_newton=max_newton,
                     stall=stall)
    mom = [dg.moments(g, ui, m) for g, ui, m in zip(grids, r.u, scene.masses)]
    return GridSolution(grids, r.u, r, mom, dict(op.rho))


def _scalars(scene, sol: GridSolution) -> dict:
    T = np.array([m.temperature for m in sol.moments])
    out = {"temperature": T, "a2": np.array([m.a2 for m in sol.moments]),
           "a3": np.array([m.a3 for m in sol.moments])}
    if scene.n_species >= 2:
        out["temperature_ratio"] = np.array(T[0] / T[1])
    return out


def check_scene(scene) -> None:
    """Raise SolverError for scenes the grid solver does not treat."""
    if scene.bath.recipe == "none":
        raise SolverError("bath.recipe = 'none': the grid solver computes driven steady states; "
                          "a freely cooling scene has none (use dsmc-check for the cooling state)")
    if np.any(scene.diffusion <= 0):
        raise SolverError("bath: every species needs a positive noise strength for a steady state")


def solve(scene, preset="standard", progress=None, **overrides):
    """Steady state of ``scene`` on radial grids; returns the dataset (method "grid").

    See ``_solve``. Small dense solves run with one BLAS thread (multithreaded OpenBLAS is
    orders of magnitude slower on them on small machines).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _solve(scene, preset, progress, **overrides)


def _solve(scene, preset="standard", progress=None, **overrides):
    """Steady state of ``scene`` on radial grids; returns the dataset (method "grid").

    ``preset``: "draft", "standard" or "fine" (or a Preset); ``overrides``: ``points`` (int or
    tuple), ``tol``, ``tail_depth``, ``randomisations``, ``c_max`` (reduced speed of every
    grid's end; default sized from the solution), or any field of ``Resolution``.
    ``progress``: callable(stage: str, step: int, residual: float) or None.
    """
    t_start = time.perf_counter()
    check_scene(scene)
    c_max_fixed = overrides.pop("c_max", None)
    p = _preset(preset, dict(overrides))
    plan = make_plan(scene)
    S = scene.n_species
    res = p.resolution
    closure = closure_temperatures(scene)
    if not closure.converged or not np.all(np.isfinite(closure.temperature)):
        raise SolverError(f"the Maxwellian closure found no steady state ({closure.message}); "
                          "the grid solver starts from it")
    theta = np.asarray(closure.temperature, float)
    total_calls = 0

    def prog(stage):
        if progress is None:
            return None
        return lambda k, r: progress(stage, k, r)

    def robust(grids, op, fp, u_start, tol, stage):
        """Newton from a rough start; pseudo-transient continuation if it stalls."""
        nonlocal total_calls
        r = _solve_on(scene, grids, op, fp, u_start, tol, prog(stage), max_newton=20, stall=6)
        total_calls += r.result.operator_calls
        if not r.result.converged:
            start = r.u if np.isfinite(r.result.residual) else u_start
            r = _solve_on(scene, grids, op, fp, start, tol, prog(stage), dt0=1.0, max_newton=80)
            total_calls += r.result.operator_calls
        return r

    c0 = np.full(S, float(c_max_fixed) if c_max_fixed else 12.0)
    sized_from_start = p.sizing_points <= 0
    if sized_from_start:
        # --- no sizing pass: size the grids from the tail of the start itself
        probe = [RadialGrid(scene.dimension, 64, float(np.sqrt(2 * theta[i] / scene.masses[i])),
                            float(c0[i])) for i in range(S)]
        sol = GridSolution(probe, initial_guess(scene, probe, theta), None, None, {})
    else:
        # --- sizing pass
        grids, op, fp = _build(scene, theta, c0, p.sizing_points, res)
        sol = robust(grids, op, fp, initial_guess(scene, grids, theta), max(p.tol, 1e-7),
                     "sizing")
        if not np.all(np.isfinite([m.temperature for m in sol.moments])):
            raise SolverError("sizing pass failed: non-finite temperatures; " + sol.result.message)
        theta = np.array([m.temperature for m in sol.moments])
    if c_max_fixed:
        c_max = np.full(S, float(c_max_fixed))
    else:
        c_max = np.array([dg.depth_speed(g, ui, m, t, p.tail_depth)
                          for g, ui, m, t in zip(sol.grids, sol.u, scene.masses, theta)])
        c_max = np.clip(1.05 * c_max, 5.0, 40.0)
    # --- final solves on the grid family of the preset, each from the previous solution
    prev_grids, prev_u = sol.grids, sol.u
    for attempt in range(4):
        sols = []
        for N in p.points:
            grids, op, fp = _build(scene, theta, c_max, N, res)
            start = _transfer(prev_grids, prev_u, grids)
            s = robust(grids, op, fp, start, p.tol, f"N={N}")
            sols.append(s)
            prev_grids, prev_u = s.grids, s.u
        # the grids must reach the tail depth; widen those that do not and solve again
        need = np.array([_depth_in_grid_units(g, ui, m, p.tail_depth)
                         for g, ui, m in zip(prev_grids, prev_u, scene.masses)])
        short = need > c_max * 1.0001
        if c_max_fixed or not np.any(short) or np.all(c_max[short] >= 40.0):
            break
        c_max = np.where(short, np.minimum(40.0, np.maximum(1.05 * need, 1.25 * c_max)), c_max)
    fine = sols[-1]
    scal = [_scalars(scene, s) for s in sols]
    budget = {}
    if len(sols) >= 2:
        r4 = (p.points[-1] / p.points[-2]) ** 4
        best = {k: scal[-1][k] + (scal[-1][k] - scal[-2][k]) / (r4 - 1.0) for k in scal[-1]}
        grid_err = {k: np.abs(scal[-1][k] - scal[-2][k]) for k in best}
    else:
        best = scal[-1]
        grid_err = {k: np.full_like(np.asarray(v, float), np.nan) for k, v in best.items()}
    # --- quadrature error: the coarser grid again with every quadrature size increased
    base = sols[0]
    if p.quadrature_check:
        # one Newton step from the converged solution with every quadrature size increased:
        # the perturbation is small, so one step gives the refined solution to second order
        grids, op, fp = _build(scene, theta, c_max, p.points[0], refined(res))
        sq = _solve_on(scene, grids, op, fp, base.u, p.tol, max_newton=1)
        total_calls += sq.result.operator_calls
        sq_scal = _scalars(scene, sq)
        quad_err = {k: np.abs(sq_scal[k] - scal[0][k]) for k in best}
    else:
        quad_err = {k: np.zeros_like(np.asarray(v, float)) for k, v in best.items()}
    err = {k: np.sqrt(grid_err[k] ** 2 + quad_err[k] ** 2) for k in best}
    for k in best:
        budget[k] = {"grid": np.asarray(grid_err[k]).tolist(),
                     "quadrature": (np.asarray(quad_err[k]).tolist() if p.quadrature_check
                                    else "not estimated (preset without quadrature check)")}
    # --- randomised angular lattices: quadrature spread
    stderr = {}
    if p.randomisations > 0:
        rng = np.random.default_rng(12345)
        reps = []
        for k in range(p.randomisations):
            grids, op, fp = _build(scene, theta, c_max, p.points[0], res, shift=float(rng.random()))
            s = _solve_on(scene, grids, op, fp, base.u, p.tol)
            total_calls += s.result.operator_calls
            reps.append(_scalars(scene, s))
        reps.append(scal[0])
        for k in best:
            arr = np.array([r[k] for r in reps])
            stderr[k] = arr.std(axis=0, ddof=1) / np.sqrt(len(arr))
    # --- diagnostics of the finest grid
    coll = dg.collisional_moments(scene, fine.grids, fine.u, res)
    e_res, f4_res, zeta = dg.balance_residuals(scene, fine.moments, coll)
    converged = all(s.result.converged for s in sols)
    messages = [s.result.message for s in sols if not s.result.converged]
    tails = [dg.tails(g, ui, m, mo) for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses,
                                                           fine.moments)]
    reach = [_depth_in_grid_units(g, ui, m, p.tail_depth) <= g.c_max * 1.0001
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
        nxt = {"quick": "draft", "draft": "standard", "standard": "fine"}.get(
            preset if isinstance(preset, str) else "", "a finer grid and quadrature")
        messages.append(f"residual of the exact steady-state moment identities {worst:.1e} "
                        f"exceeds {p.residual_limit:g}: the discretisation is too coarse for this "
                        f"scene; use {nxt!r}" if nxt != "a finer grid and quadrature" else
                        f"residual of the exact steady-state moment identities {worst:.1e} "
                        f"exceeds {p.residual_limit:g}: use a finer grid and quadrature")
    if not all(np.isfinite(best["temperature"])):
        status = STATUS_FAILED
        messages.append("non-finite temperature")
    msg = "; ".join(messages) if messages else fine.result.message

    # --- dataset
    ds = new_dataset(scene, "grid")
    add_reduced_speed_coords(ds)
    for k, v in best.items():
        dims = ("species",) if np.ndim(v) else ()
        set_var(ds, k, dims, v)
        set_var(ds, k + "_error", dims, err[k],
                comment="sqrt(grid^2 + quadrature^2): grid = change between the two grids "
                        "(conservative for the extrapolated value), quadrature = change under "
                        "refined quadrature on the coarser grid")
        if k in stderr:
            set_var(ds, k + "_stderr", dims, stderr[k],
                    comment="spread over randomly shifted angular lattices")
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
    Nf = fine.grids[0].points
    node = np.arange(Nf)
    ds.coords["node"] = ("node", node)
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
    set_var(ds, "phi", ("species", "c_tail"), [t[0] for t in tails])
    set_var(ds, "tail_exponent", ("species", "c_tail"), [t[1] for t in tails])
    set_var(ds, "overpopulation", ("species", "c_tail"), [t[2] for t in tails])
    set_var(ds, "tail_speed", "species", [t[3] for t in tails])
    set_var(ds, "speed_pdf", ("species", "c_bin"),
            [dg.speed_pdf(g, ui, m, mo) for g, ui, m, mo in zip(fine.grids, fine.u, scene.masses,
                                                                fine.moments)])
    set_var(ds, "component_pdf", ("species", "w_bin"),
            [dg.component_pdf(g, ui, m, mo) for g, ui, m, mo in zip(fine.grids, fine.u,
                                                                    scene.masses, fine.moments)])
    set_var(ds, "c_max", "species", c_max, long_name="end of the radial grid in reduced speed "
            "of the scale temperature", units="1")
    set_var(ds, "iterations", (), total_calls, long_name="collision-operator evaluations",
            units="1")
    wall = time.perf_counter() - t_start
    set_var(ds, "wall_time", (), wall)
    set_status(ds, status, msg)
    ds.attrs.update({
        "plan": json.dumps(plan),
        "preset": preset if isinstance(preset, str) else "custom",
        "solver_settings": json.dumps({"points": list(p.points), "sizing_points": p.sizing_points,
                                       "tol": p.tol, "tail_depth": p.tail_depth,
                                       "randomisations": p.randomisations,
                                       "resolution": asdict(res),
                                       "scale_temperature": theta.tolist(),
                                       "c_max": c_max.tolist()}),
        "closure_temperature": json.dumps(np.asarray(closure.temperature).tolist()),
        "newton_steps": json.dumps([s.result.newton_steps for s in sols]),
        "error_budget": json.dumps(budget),
        "gain_mass_factor_max_deviation": float(max(abs(r - 1.0) for r in fine.op_rho.values())),
    })
    return ds


# ---------------------------------------------------------------- command line
def add_arguments(p) -> None:
    p.add_argument("--points", type=int, default=None, help="points of the coarser final grid "
                   "(the finer has twice as many with Richardson presets)")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _progress_printer(stream=sys.stderr):
    def show(stage, k, r):
        stream.write(f"\r  {stage}: Newton step {k}, residual {r:.2e}   ")
        stream.flush()
    return show


def cli_run(args) -> int:
    from .cli import scene_from_args

    scene = scene_from_args(args)
    grid_opts = dict(getattr(scene, "grid", {}) or {})
    preset = args.preset or grid_opts.get("preset", "standard")
    over = {}
    if getattr(args, "points", None):
        base = _preset(preset, {}).points
        over["points"] = tuple(args.points * x // base[0] for x in base)
    for key, name in (("points", "points"), ("tail_depth", "tail_depth"), ("c_max", "c_max"),
                      ("tolerance", "tol"), ("randomisations", "randomisations")):
        if key in grid_opts and name not in over:
            over[name] = grid_opts[key]
    quiet = getattr(args, "quiet", False) or not sys.stderr.isatty()
    try:
        ds = solve(scene, preset=preset, progress=None if quiet else _progress_printer(), **over)
    except SolverError as exc:
        from .cli import UserError
        raise UserError(str(exc)) from None
    if not quiet:
        sys.stderr.write("\n")
    print(report(ds, scene))
    if args.output:
        write_dataset(ds, args.output)
        print(f"wrote {args.output}")
    return 0 if int(ds["status"]) == STATUS_OK else 1


def report(ds, scene) -> str:
    """Short human summary of a grid result, with the closure for comparison."""
    closure = json.loads(ds.attrs["closure_temperature"])
    lines = [f"scene {scene.name}: grid solver, preset {ds.attrs['preset']}, "
             f"status {int(ds['status'])} ({ds.attrs['message']})"]
    lines.append(f"  {'species':<10} {'T_i/T_b':>12} {'+-':>8} {'closure':>10} {'a2':>10} "
                 f"{'+-':>8} {'a3':>10}")
    for k, name in enumerate(scene.names):
        lines.append(f"  {name:<10} {float(ds.temperature[k]):12.7f} "
                     f"{float(ds.temperature_error[k]):8.1e} {closure[k]:10.6f} "
                     f"{float(ds.a2[k]):10.6f} {float(ds.a2_error[k]):8.1e} {float(ds.a3[k]):10.6f}")
    if "temperature_ratio" in ds:
        lines.append(f"  T_1/T_2 = {float(ds.temperature_ratio):.7f} "
                     f"+- {float(ds.temperature_ratio_error):.1e}   (closure "
                     f"{closure[0] / closure[1]:.6f})")
    lines.append(f"  energy-balance residual {np.abs(ds.energy_residual.values).max():.1e}, "
                 f"v^4 residual {np.abs(ds.fourth_moment_residual.values).max():.1e}, "
                 f"mass residual {np.abs(ds.mass_residual.values).max():.1e}")
    lines.append(f"  {int(ds.iterations)} operator evaluations, wall time "
                 f"{float(ds.wall_time):.2f} s")
    return "\n".join(lines)
