"""Anisotropic homogeneous states on Cartesian grids (d = 2): steady states and relaxation.

    solve(scene, preset="standard", progress=None) -> xarray.Dataset (shared schema)

For scenes the radial grids cannot hold (docs/physics.md#anisotropy): a bath temperature per axis
(recipe 1 or 2, T_b = diag(T_x, T_y)), a constant force F_i per species, an anisotropic or
drifting initial state. Unknowns u_i = ln f_i on one Cartesian grid per species
(``grid.cartesian``), operators ``operators.cartesian_collision`` and ``operators.cartesian_fp``.

Steady state: Newton-Krylov on the relative residual

    R_i = (sum_j J_ij + FP_i f_i) / (nu_i f_i) + (sum W f_i - n_i) / n_i,

(the second term, constant over the nodes, restores regularity: the rows of one species are
dependent because every pair conserves mass exactly, and it pins the mass), GMRES with
finite-difference Jacobian-vector products (one operator call each), right-preconditioned by
the local part of the Jacobian, -diag(gain_i / (nu_i f_i)) + diag(1/nu_i) dP_i/du (a sparse
9-point cross per species, factorised by SuperLU), Eisenstat-Walker forcing terms and
backtracking on the RMS residual. A dense Jacobian (N^2 x N^2 per species pair, 134 MB at
64 x 64) is never formed.

Pipeline of ``solve``: closure temperatures -> sizing solve on a coarse grid (re-centres every
grid at the computed drift and rescales it per axis to the computed temperatures) -> two final
grids (N and 2N per axis), each started from the previous solution, Richardson extrapolation
(fourth order) with |X_2N - X_N| as the grid error, a refined-quadrature Newton step for the
quadrature error -> diagnostics (the exact per-axis moment identities by an independent
weak-form quadrature) -> dataset.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace

import numpy as np

from .closure import closure_temperatures
from .operators.cartesian_collision import CartesianResolution
from .methods.grid_budget import richardson
from .scene import SceneError
from .operators.cartesian_balance import balance_residuals  # noqa: F401
from .solvers.newton_krylov import NKResult, Problem, newton_krylov  # noqa: F401
from .anisotropic_build import (Solution, build, maxwellian_start, refined,  # noqa: F401
                                scalars as _scalars, solve_on, transfer_start)


# ---------------------------------------------------------------- scene fields
@dataclass(frozen=True)
class Driving:
    """Per-species bath and force of an anisotropic scene: friction beta_i, diffusion per axis
    D_ik, acceleration F_ik / m_i; bath temperature per axis T_k."""

    friction: np.ndarray
    diffusion: np.ndarray     # (S, 2)
    accel: np.ndarray         # (S, 2)
    force: np.ndarray         # (S, 2)
    axis_temperatures: np.ndarray  # (2,)


def driving(scene, axis_temperatures=None, forces=None) -> Driving:
    """Bath and forces from the scene (``scene.bath.axis_temperatures``,
    ``scene.species[i].force`` where present) or the arguments; SceneError where undefined."""
    S = scene.n_species
    if scene.dimension != 2:
        raise SceneError(f"system.dimension = {scene.dimension}: the anisotropic (Cartesian) "
                         "representation exists for d = 2 only (the axisymmetric d = 3 grid is "
                         "not built)")
    if axis_temperatures is None:
        axis_temperatures = getattr(scene.bath, "axis_temperatures", None)
    if forces is None:
        fs = [getattr(s, "force", None) for s in scene.species]
        forces = None if all(f is None for f in fs) else [f if f is not None else (0.0, 0.0)
                                                          for f in fs]
    rec = scene.bath.recipe
    if rec == "none":
        raise SceneError("bath.recipe = 'none': no driven steady state (the Cartesian solver "
                         "needs a bath)")
    Tb = float(scene.bath_temperature)
    if axis_temperatures is None:
        Tk = np.full(2, Tb)
    else:
        Tk = np.asarray(axis_temperatures, float).ravel()
        if Tk.size != 2 or not np.all(np.isfinite(Tk)) or np.any(Tk <= 0):
            raise SceneError(f"bath.temperature = {np.asarray(axis_temperatures).tolist()}: need "
                             "2 positive numbers [T_x, T_y] in d = 2")
        if rec == "white_noise" and Tk[0] != Tk[1]:
            raise SceneError("bath.temperature per axis: only with friction (recipe 1 or 2); "
                             "white noise has no bath temperature")
    F = np.zeros((S, 2)) if forces is None else np.asarray(forces, float).reshape(S, 2)
    if not np.all(np.isfinite(F)):
        raise SceneError(f"species.force = {F.tolist()}: must be finite")
    beta = np.asarray(scene.friction, float)
    if np.any(F != 0) and np.all(beta == 0):
        raise SceneError("species.force with bath.recipe = 'white_noise': no friction balances "
                         "the force (collisions conserve total momentum), so there is no steady "
                         "state; use recipe 1 or 2")
    m = scene.masses
    if rec == "white_noise":
        D = np.repeat(np.asarray(scene.diffusion, float)[:, None], 2, axis=1)
    else:
        D = beta[:, None] * Tk[None, :] / m[:, None]
    if np.any(D.sum(1) <= 0):
        raise SceneError("bath: every species needs a positive noise strength")
    return Driving(beta, D, F / m[:, None], F, Tk)


def closure_mobility(scene, temperatures=None, drv: Driving | None = None) -> np.ndarray:
    """Linear response of the drifts to small forces at the closure level (Maxwellians at T_i
    with small drifts u_i; docs/physics.md#anisotropy). Momentum balance of species i (d = 2):

        n_i F_i - n_i m_i beta_i u_i - sum_{j != i} K_ij (u_i - u_j) = 0,
        K_ij = 2 (1 + alpha_ij) m_i m_j / (m_i + m_j) sigma_ij n_i n_j s_ij sqrt(pi / 2),

    s_ij^2 = T_i / m_i + T_j / m_j: the weak-form transfer -(1 + alpha) m_red sigma B_3
    <|g| g> linearised in the drift difference, <|c + D| (c + D)> = (1 + 1/d) <|c|> D for a
    Gaussian relative velocity c (B_3 = 4/3, <|c|> = s sqrt(pi/2) in 2-D). Returns the matrix
    M with u_i = sum_k M_ik F_k (the mobility of species i under a force on i is M_ii)."""
    drv = drv or driving(scene)
    m, n = scene.masses, scene.densities
    S = scene.n_species
    T = (np.asarray(temperatures, float) if temperatures is not None
         else np.asarray(closure_temperatures(scene).temperature, float))
    A = np.diag(n * m * drv.friction)
    for i in range(S):
        for j in range(S):
            if i != j:
                s = np.sqrt(T[i] / m[i] + T[j] / m[j])
                K = (2.0 * (1.0 + scene.restitution[i, j]) * m[i] * m[j] / (m[i] + m[j])
                     * scene.sigma[i, j] * n[i] * n[j] * s * np.sqrt(np.pi / 2.0))
                A[i, i] += K
                A[i, j] -= K
    return np.linalg.solve(A, np.diag(n))


# ---------------------------------------------------------------- presets
@dataclass(frozen=True)
class CartesianPreset:
    points: tuple = (32, 64)
    resolution: CartesianResolution = CartesianResolution()
    tol: float = 1e-9
    sizing_points: int = 20
    c_max: float = 7.5
    quadrature_check: bool = True
    coarse_points: int = 16       # two-level preconditioner's coarse grid (0: local only)
    sizing_c_max: float = 5.0     # the sizing solve only places and scales the grids
    sizing_tol: float = 1e-3
    # quadrature defect correction (``anisotropic_defect``): the accurate quadrature whose
    # defect against ``resolution`` is measured on points[0] and carried to points[1] (None:
    # the accurate quadrature on both grids, Richardson and a quadrature check)
    defect: CartesianResolution | None = None
    defect_check: int = 24        # third grid for the defect's grid dependence
    defect_tol: float = 1e-4      # Newton tolerance on points[0]
    max_richardson: int = 10      # preconditioned Richardson iterations on points[1]
    defect_at_start: bool = False  # defect measured at the sizing state: no cheap-only solve
    quadrature_points: int = 0    # grid of the refined-quadrature defect (0: a ninth rule)
    defect_extrapolation: float = 0.0  # 1: the defect's grid dependence extrapolated to N
    defect_factor: float = 2.0    # the defect part: this times the (extrapolation's) effect
    refresh_fine: bool = False    # the coarse Jacobian formed again at points[1]'s start
    anderson: int = 0             # Anderson depth of the Richardson solve on points[1] (0: plain)
    coarse_anderson: bool = False  # points[0] by Anderson-Richardson too (Newton-Krylov if stalled)
    scalar_tol: float = 0.0       # Anderson stops once its next correction moves T_i,k by less
    #                               than this relative (a2: 10x; 0: off)
    defect_disc: float = 0.0      # the defect measured on points[1] itself inside this many
    #                               thermal speeds (``operators.cartesian_disc``; 0: off)
    refined_source: bool = False  # the refined quadrature's defect on quadrature_points carried
    #                               into points[1]'s source as well
    defect_points: int = 0        # the defect pipeline's first grid in place of points[0] (0:
    #                               points[0]; a ``points`` override clears it). points[0] stays
    #                               the coarser grid of the relaxation preset of the same name


#: pseudo-transient steps allowed to the sizing solve on the narrow width before the full one
#: (paper_default with the bath [1.4, 0.6]: 18.4 -> 14.5 s CPU at draft; [1.2, 0.8] needs
#: between 6 and 10 of them: with 5 its full-width fallback failed)
NARROW_PTC = 20

PRESETS = {
    "quick": CartesianPreset(points=(16, 24), resolution=CartesianResolution(3, 1.5, 5.0, 10, 3),
                             tol=1e-7, sizing_points=0, c_max=6.5, quadrature_check=False),
    "draft": CartesianPreset(points=(32, 64), resolution=CartesianResolution(3, 1.5, 5.0, 10, 3),
                             defect_points=24, tol=3e-5, sizing_points=16, c_max=6.5,
                             coarse_points=12, sizing_tol=1e-2,
                             defect=CartesianResolution(4, 1.0, 5.0, 16, 5), defect_check=18,
                             quadrature_points=12, defect_disc=2.5, defect_factor=2.0,
                             refresh_fine=True, anderson=3, coarse_anderson=True,
                             max_richardson=15, scalar_tol=3e-5),
    "draft-direct": CartesianPreset(points=(20, 32),
                                    resolution=CartesianResolution(4, 1.5, 5.0, 16, 3), tol=1e-8,
                                    sizing_points=16, c_max=6.5),
    "standard": CartesianPreset(points=(32, 48), resolution=CartesianResolution(4, 1.0, 5.0, 16, 3),
                                tol=1e-9, sizing_points=20, c_max=6.5),
}
"""Accuracy presets. Measured on ``paper_default`` (N = 16, Newton to 1e-9): against the
quadrature (6, 1.0, 6, 24, 4), T_i changes by 3e-4 with (4, 1.0, 6, 16, 3), 4e-5 with
(4, 1.5, 6, 16, 3), 5e-3 with (3, 1.5, 6, 10, 2) and with two impact points (impact = 2 is the
dominant error), not at all when the partner range drops from 6 to 5 thermal speeds.

``draft`` (the default of ``kinetic run`` on anisotropic scenes) solves 64 x 64 per species with
the quick quadrature plus the defect of the quadrature (4, 1.0, 5, 16, 5), within 1e-5 in T_i of
(8, 1.0, 6, 32, 7) at 32 x 32 on paper_default (``anisotropic_defect``); ``draft-direct`` is the
earlier draft: the draft quadrature on 20 and 32, Richardson and a quadrature check. ``draft``
iterates by Anderson-accelerated Richardson with a stop on the observables (``anderson``,
``coarse_anderson``, ``scalar_tol``) and forms the coarse Jacobian again at the 64 x 64 start
(``refresh_fine``). The defect is measured on 24 x 24 (``defect_points``; points[0] = 32 is
the grid of the ``draft`` relaxation preset) and carried to 64 x 64 outside the central
disc of 2.5 thermal speeds; inside it the accurate quadrature is evaluated on 64 x 64 itself at
the start (``defect_disc``, ``operators.cartesian_disc``): the defect carried from 32 x 32 alone
has a spike at the nodes next to the partner's drift and a bulk part that change with the grid,
and left T_i,k on the bath [1.5, 0.5] -4.7e-4 to -1.8e-3 (relative) off its Cartesian reference
(``tests/benchmarks/cartesian_bath_reference.py``). Measured (``cartesian_operator_cost.py
--preset [--bath]``: CPU time of ``anisotropic.solve``, one thread, medians of 3 on the shared
2-core machine; T relative, a2 absolute): the bath [1.5, 0.5] 8.9 s (sizing 32 calls of 16^2,
stages 25 calls), T_i -3.6e-5, -1.3e-5 (bars 1.3e-3, 8.6e-4), T_i,k -2.9e-5, -4.5e-5, +1.7e-5,
-6.4e-5 (bars 1.1e-3 to 1.7e-3), a2 +4.5e-5, -2.0e-5 (bars 1.2e-3, 1.0e-3) against the
reference; paper_default 7.9 s, T_i -9.8e-6, -5.2e-5 (bars 1.5e-3, 1.2e-3), a2 +2.7e-5,
+5e-7 against the radial fine preset. The earlier draft (points 32 and 64, no disc, checks on
24 and 16, scalar_tol 1e-5): 11.5-12.6 s and T_i,k -4.7e-4 to -1.8e-3 on the bath, 9.1-9.9 s on
paper_default. The largest part of the bars is the grid part |X_64 - X_24| (about 1e-4
absolute); they lie 15-100 times above these errors. The T_i,k errors are partly a
cancellation: the accurate quadrature alone on 64^2 is +1.8e-5 to +1.0e-4 off the reference
(its refined-quadrature change), and the result, with the disc's defect taken at the
interpolated start, -4.7e-5 to -1.4e-4 off that. A second bath, [1.4, 0.6], against its
reference: T_i, T_i,k within -1.3e-5 to -5.3e-5, a2 +4.3e-5, -3.7e-6 (bars 9.2e-4 to 1.6e-3;
the earlier draft -2.7e-4 to -8.8e-4, its a2_1 bar missed by 1.3x), but 19.6 s: its sizing
solve stalls at c_max 5 (166 calls of pseudo-transient continuation) before the full width
converges (56 calls)."""


def _preset(preset, overrides) -> CartesianPreset:
    if isinstance(preset, CartesianPreset):
        p = preset
    elif preset in PRESETS:
        p = PRESETS[preset]
    else:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    res_keys = {k: overrides.pop(k) for k in list(overrides)
                if k in CartesianResolution.__dataclass_fields__}
    if res_keys:
        p = replace(p, resolution=replace(p.resolution, **res_keys))
    if overrides.get("points") is not None:
        pts = overrides.pop("points")
        pts = (int(pts),) if np.isscalar(pts) else tuple(int(x) for x in pts)
        if any(x < 12 for x in pts):
            raise ValueError(f"points = {pts}: each Cartesian grid needs at least 12 per axis")
        p = replace(p, points=pts, defect_points=0)
    overrides.pop("points", None)
    for k in list(overrides):
        if k in CartesianPreset.__dataclass_fields__ and overrides[k] is not None:
            p = replace(p, **{k: overrides.pop(k)})
    if overrides:
        raise ValueError(f"unknown solver option(s): {', '.join(overrides)}")
    return p


def start_state(scene, drv: Driving):
    """Scale temperatures per axis (Maxwellian closure at the mean bath temperature, scaled by
    (T_k / mean T_k)^(1/2)) and drifts from ``closure_mobility`` of the first solve."""
    Tk = drv.axis_temperatures
    iso = scene if np.all(Tk == scene.bath_temperature) else \
        scene.with_field("bath.temperature", float(Tk.mean()))
    cl = closure_temperatures(iso)
    if not cl.converged or not np.all(np.isfinite(cl.temperature)):
        raise ValueError(f"the Maxwellian closure found no steady state ({cl.message})")
    # collisions isotropise part of the bath's anisotropy: start halfway (geometrically)
    theta = np.asarray(cl.temperature, float)[:, None] * np.sqrt(Tk / Tk.mean())[None, :]
    # drifts from the closure's linear response (Maxwellian mutual friction), not F/(m beta):
    # with a partner species the mutual friction can cut the drift by an order of magnitude
    drift = closure_mobility(iso, cl.temperature, drv) @ drv.force
    return theta, drift


def solve(scene, preset="standard", progress=None, axis_temperatures=None, forces=None,
          **overrides):
    """Steady state of an anisotropic 2-D scene on Cartesian grids; returns the dataset
    (method "grid", attribute representation = "cartesian").

    ``axis_temperatures`` (T_x, T_y) and ``forces`` (S x 2) override the scene's fields
    (``scene.bath.axis_temperatures``, ``scene.species[i].force``); ``overrides``: ``points``,
    ``tol``, ``c_max``, ``sizing_points``, ``quadrature_check`` or any field of
    ``CartesianResolution``. ``progress``: callable(stage, step, residual) or None.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _solve(scene, preset, progress, axis_temperatures, forces, overrides)


def _solve(scene, preset, progress, axis_temperatures, forces, overrides):
    t0 = time.perf_counter()
    drv = driving(scene, axis_temperatures, forces)
    p = _preset(preset, dict(overrides))
    res = p.resolution
    theta, drift = start_state(scene, drv)
    calls = 0

    def prog(stage):
        return None if progress is None else (lambda k, r: progress(stage, k, r))

    start = maxwellian_start(scene, theta, drift)
    if p.sizing_points > 0:
        # the sizing solve sets only the grids' centres and scales (moments to ~1e-3): a
        # narrower grid, the quick quadrature and a loose tolerance (24 instead of 77 calls)
        # a force: the full width at once (c_max 5 stalls, below). Not for an anisotropic
        # bath: [1.5, 0.5] converges at c_max 5 in 32 calls, at 6.5 from the Maxwellian in 60
        # the narrow width is a fast path: at most NARROW_PTC pseudo-transient steps on it
        # ([1.4, 0.6] stalled there for 166, 222 calls, then the full width took 56)
        cm = p.c_max if np.any(drv.force != 0) else p.sizing_c_max
        sol = solve_on(scene, drv, theta, drift, p.sizing_points, cm,
                       PRESETS["quick"].resolution, start, max(p.tol, p.sizing_tol),
                       prog("sizing"), max_ptc=NARROW_PTC if cm < p.c_max else 60)
        calls += sol.result.operator_calls
        if not sol.result.converged and cm < p.c_max:
            # too narrow for this scene (a drifting species: paper_default with a force 0.05
            # stalls at a residual of 26 with c_max 5, converges with 6.5): the full width
            sol = solve_on(scene, drv, theta, drift, p.sizing_points, p.c_max,
                           PRESETS["quick"].resolution, start, max(p.tol, p.sizing_tol),
                           prog("sizing"))
            calls += sol.result.operator_calls
        theta = np.array([m["temperature_axis"] for m in sol.moments])
        drift = np.array([m["drift"] for m in sol.moments])
        if not np.all(np.isfinite(theta)) or np.any(theta <= 0):
            raise ValueError("sizing pass failed: " + sol.result.message)
        start = transfer_start(sol)
    if p.defect is not None:
        from .anisotropic_defect import defect_pipeline
        if len(p.points) != 2:
            raise ValueError(f"points = {p.points}: the defect pipeline needs two grids")
        sols, best, err, parts, more, stages = defect_pipeline(scene, drv, p, theta, drift,
                                                               start, prog)
        fine = sols[-1]
        mres, eres = balance_residuals(scene, drv, fine.grids, fine.u)
        from .anisotropic_dataset import cartesian_dataset
        ds = cartesian_dataset(scene, drv, p, preset, sols, best, err, parts["grid"], None,
                               mres, eres, calls + more, time.perf_counter() - t0, parts=parts)
        ds.attrs["stages"] = json.dumps([[f"sizing {p.sizing_points}^2", calls, None]]
                                        + [[a, b, round(c, 3)] for a, b, c in stages])
        if p.defect_points:
            settings = json.loads(ds.attrs["solver_settings"])
            settings["points"] = [int(p.defect_points), int(p.points[1])]
            ds.attrs["solver_settings"] = json.dumps(settings)
        return ds
    sols = []
    for N in p.points:
        s = solve_on(scene, drv, theta, drift, N, p.c_max, res, start, p.tol, prog(f"N={N}"),
                     coarse_points=p.coarse_points or None)
        calls += s.result.operator_calls
        sols.append(s)
        start = transfer_start(s)
    scal = [_scalars(scene, s) for s in sols]
    best, grid_err = richardson(p.points, scal)
    if p.quadrature_check:
        base = sols[0]
        sq = solve_on(scene, drv, theta, drift, p.points[0], p.c_max, refined(res),
                      transfer_start(base), p.tol, max_newton=1,
                      coarse_points=p.coarse_points or None)
        calls += sq.result.operator_calls
        sq_scal = _scalars(scene, sq)
        quad_err = {k: np.abs(sq_scal[k] - scal[0][k]) for k in best}
    else:
        quad_err = {k: np.zeros_like(np.asarray(v, float)) for k, v in best.items()}
    err = {k: np.sqrt(grid_err[k] ** 2 + quad_err[k] ** 2) for k in best}
    fine = sols[-1]
    mres, eres = balance_residuals(scene, drv, fine.grids, fine.u)
    from .anisotropic_dataset import cartesian_dataset
    return cartesian_dataset(scene, drv, p, preset, sols, best, err, grid_err, quad_err, mres, eres,
                             calls,
                    time.perf_counter() - t0)
