"""Anisotropic homogeneous steady states in d = 3 with one distinguished axis (z) on
axisymmetric grids f_i(v_par, v_perp) (docs/physics.md#anisotropy).

    solve(scene, preset="standard", axis_temperatures=None, forces=None) -> xarray.Dataset

Scenes: a bath temperature per axis with T_x = T_y (``[bath] temperature = [T_p, T_p, T_z]``),
constant forces along z (``force = [0, 0, F_z]``), or an isotropic 3-D scene. Unknowns
u_i = ln f_i on one ``grid.axisymmetric.AxisymmetricGrid`` per species; operators
``operators.axisymmetric_collision`` and ``operators.axisymmetric_fp``; the steady residual and
the Newton-Krylov solver of the Cartesian pipeline (``solvers.newton_krylov``: the same
relative residual, local sparse preconditioner, pseudo-transient fallback) through
``Problem`` (whose grids give their own node weights).

Pipeline of ``solve``: closure temperatures -> sizing solve on a coarse grid (centres every
grid at the computed drift, scales it to the computed T_par, T_perp) -> two final grids, each
started from the previous solution, fourth-order Richardson extrapolation with the change as
the grid error -> a solve with refined quadrature on the first grid for the quadrature
error -> the exact moment identities by an independent weak-form quadrature -> dataset
(``axisymmetric_dataset``; the variables of the Cartesian dataset, axis = parallel,
perpendicular).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from .anisotropic import Driving
from .anisotropic_build import (Solution, maxwellian_start,  # noqa: F401  (re-exported)
                                scalars as _scalars, transfer_start)
from .closure import closure_temperatures
from .grid.axisymmetric import AxisymmetricGrid
from .methods.grid_budget import richardson
from .operators.axisymmetric_collision import (AxisymmetricCollisionOperator,
                                               AxisymmetricResolution, weak_moments)
from .operators.axisymmetric_fp import AxisymmetricFokkerPlanck
from .scene import SceneError
from .solvers.newton_krylov import Problem, newton_krylov

__all__ = ["solve", "driving", "build", "AxisymmetricPreset", "PRESETS",
           "balance_residuals", "closure_mobility"]


def driving(scene, axis_temperatures=None, forces=None) -> Driving:
    """Bath and forces of a 3-D scene as a ``Driving`` whose two axis components are
    (parallel = z, perpendicular): ``axis_temperatures`` (T_x, T_y, T_z) with T_x = T_y,
    ``forces`` (S, 3) along z (the scene's fields where the arguments are None)."""
    S = scene.n_species
    if scene.dimension != 3:
        raise SceneError(f"system.dimension = {scene.dimension}: the axisymmetric representation "
                         "is for d = 3")
    if axis_temperatures is None:
        axis_temperatures = getattr(scene.bath, "axis_temperatures", None)
    if forces is None:
        fs = [getattr(s, "force", None) for s in scene.species]
        forces = None if all(f is None for f in fs) else [f if f is not None else (0.0,) * 3
                                                          for f in fs]
    rec = scene.bath.recipe
    if rec == "none":
        raise SceneError("bath.recipe = 'none': no driven steady state")
    Tb = float(scene.bath_temperature)
    if axis_temperatures is None:
        Tk = np.full(2, Tb)
    else:
        T3 = np.asarray(axis_temperatures, float).ravel()
        if T3.size != 3 or not np.all(np.isfinite(T3)) or np.any(T3 <= 0):
            raise SceneError(f"bath.temperature = {T3.tolist()}: need 3 positive numbers "
                             "[T_x, T_y, T_z] in d = 3")
        if T3[0] != T3[1]:
            raise SceneError(f"bath.temperature = {T3.tolist()}: the axisymmetric grid needs "
                             "T_x = T_y (z is the distinguished axis)")
        if rec == "white_noise" and T3[2] != T3[0]:
            raise SceneError("bath.temperature per axis: only with friction (recipe 1 or 2)")
        Tk = np.array([T3[2], T3[0]])
    F3 = np.zeros((S, 3)) if forces is None else np.asarray(forces, float).reshape(S, 3)
    if not np.all(np.isfinite(F3)):
        raise SceneError(f"species.force = {F3.tolist()}: must be finite")
    if np.any(F3[:, :2] != 0):
        raise SceneError(f"species.force = {F3.tolist()}: the axisymmetric grid needs forces "
                         "along z only ([0, 0, F_z])")
    beta = np.asarray(scene.friction, float)
    if np.any(F3 != 0) and np.all(beta == 0):
        raise SceneError("species.force with bath.recipe = 'white_noise': no friction balances "
                         "the force; use recipe 1 or 2")
    m = scene.masses
    if rec == "white_noise":
        D = np.repeat(np.asarray(scene.diffusion, float)[:, None], 2, axis=1)
    else:
        D = beta[:, None] * Tk[None, :] / m[:, None]
    if np.any(D.sum(1) <= 0):
        raise SceneError("bath: every species needs a positive noise strength")
    F = np.zeros((S, 2))
    F[:, 0] = F3[:, 2]
    return Driving(beta, D, F / m[:, None], F, Tk)


def closure_mobility(scene, temperatures, drv: Driving) -> np.ndarray:
    """Drifts' linear response to small forces along the axis at the closure level (d = 3):
    n_i F_i - n_i m_i beta_i u_i - sum_j K_ij (u_i - u_j) = 0 with
    K_ij = (1 + alpha) m_red sigma^2 B_3 (4/3) <|c|> n_i n_j, B_3 = pi/2, <|c|> = s (8/pi)^(1/2),
    s^2 = T_i/m_i + T_j/m_j (as ``anisotropic.closure_mobility``, d = 3). Returns M, u = M F."""
    m, n = scene.masses, scene.densities
    S = scene.n_species
    T = np.asarray(temperatures, float)
    A = np.diag(n * m * drv.friction)
    for i in range(S):
        for j in range(S):
            if i != j:
                s = np.sqrt(T[i] / m[i] + T[j] / m[j])
                K = ((1.0 + scene.restitution[i, j]) * m[i] * m[j] / (m[i] + m[j])
                     * scene.sigma[i, j] ** 2 * (np.pi / 2.0) * (4.0 / 3.0)
                     * s * np.sqrt(8.0 / np.pi) * n[i] * n[j])
                A[i, i] += K
                A[i, j] -= K
    return np.linalg.solve(A, np.diag(n))


@dataclass(frozen=True)
class AxisymmetricPreset:
    points: tuple = (16, 24)       # nodes along the axis; perp_ratio of them in v_perp
    perp_ratio: float = 1.0
    # measured on spheres_3d-like anisotropic Maxwellians at N = 16: strong- against weak-form
    # energy moments within 3e-3 of the largest (2e-2 with the operator's default quadrature)
    resolution: AxisymmetricResolution = AxisymmetricResolution(4, 1.0, 5.0, 8, 4, 3, 6)
    tol: float = 1e-8
    sizing_points: int = 12
    c_max: float = 6.5
    sizing_c_max: float = 5.5
    quadrature_check: bool = True


PRESETS = {
    "quick": AxisymmetricPreset(points=(12, 16), sizing_points=0, tol=1e-7,
                                resolution=AxisymmetricResolution(3, 1.5, 5.0, 6, 3, 2, 4),
                                quadrature_check=False),
    "standard": AxisymmetricPreset(),
    "fine": AxisymmetricPreset(points=(24, 32), resolution=AxisymmetricResolution(
        4, 1.0, 5.0, 10, 5, 3, 6)),
}


def refined(res: AxisymmetricResolution) -> AxisymmetricResolution:
    return replace(res, partner=res.partner + 1, polar=res.polar + 4, azimuth=res.azimuth + 2,
                   impact=res.impact + 1, impact_azimuths=res.impact_azimuths + 2)


def build(scene, drv: Driving, theta, drift, points, c_max, res, perp_ratio=1.0, shift=0.5):
    """Grids (centred at ``drift`` along the axis, scaled to ``theta`` (S, 2) = (T_par,
    T_perp)), collision and bath operators."""
    m = scene.masses
    M = max(8, int(round(perp_ratio * points)))
    grids = [AxisymmetricGrid(int(points), float(drift[i]),
                              tuple(float(np.sqrt(2 * theta[i][k] / m[i])) for k in range(2)),
                              float(c_max), M) for i in range(scene.n_species)]
    op = AxisymmetricCollisionOperator(scene, grids, res, shift=shift)
    fps = [AxisymmetricFokkerPlanck(g, drv.friction[i], drv.diffusion[i], drv.accel[i][0])
           for i, g in enumerate(grids)]
    return grids, op, fps


#: growth limit of a Newton step in e-folds per node (``newton_krylov``'s default 5 clips the
#: tail's rise from a closure Maxwellian into a kinked ln f whose residual is larger than the
#: start's: spheres_3d stalled at a max residual of 16 with 5)
MAX_STEP = 40.0


def solve_on(scene, drv, theta, drift, points, c_max, res, u_start, tol, perp_ratio=1.0,
             max_newton=30, progress=None, max_step=MAX_STEP) -> Solution:
    grids, op, fps = build(scene, drv, theta, drift, points, c_max, res, perp_ratio)
    problem = Problem(scene, grids, op, fps)
    r = newton_krylov(problem, u_start(grids), tol=tol, max_newton=max_newton,
                      progress=progress, max_step=max_step)
    mom = [g.moments(ui, m) for g, ui, m in zip(grids, r.u, scene.masses)]
    return Solution(grids, r.u, r, mom)


def start_state(scene, drv: Driving):
    """Scale temperatures (T_par, T_perp) and drifts along the axis: the Maxwellian closure at
    the mean bath temperature, scaled by (T_k / mean T)^(1/2), drifts by ``closure_mobility``."""
    Tk = drv.axis_temperatures
    Tmean = float((Tk[0] + 2.0 * Tk[1]) / 3.0)
    iso = scene if np.all(Tk == scene.bath_temperature) else \
        scene.with_field("bath.temperature", Tmean)
    cl = closure_temperatures(iso)
    if not cl.converged or not np.all(np.isfinite(cl.temperature)):
        raise ValueError(f"the Maxwellian closure found no steady state ({cl.message})")
    theta = np.asarray(cl.temperature, float)[:, None] * np.sqrt(Tk / Tmean)[None, :]
    drift = closure_mobility(iso, cl.temperature, drv) @ drv.force[:, 0]
    return theta, drift


def balance_residuals(scene, drv: Driving, grids, u):
    """Exact moment identities of a steady state (docs/physics.md#exact-identities, per
    direction): momentum sum_j int v_z J_ij + n_i (a_i - beta_i <v_z>) = 0; energy
    sum_j int v_z^2 J_ij + n_i (2 D_par - 2 beta <v_z^2> + 2 a <v_z>) = 0 and
    sum_j int v_perp^2 J_ij + n_i (4 D_perp - 2 beta <v_perp^2>) = 0, the collisional moments
    from the independent weak-form quadrature (``weak_moments``). Returns (momentum (S,),
    energy (S, 2)), relative as in ``anisotropic.balance_residuals``."""
    coll, gross = weak_moments(scene, grids, u)
    S = scene.n_species
    mres, eres = np.zeros(S), np.zeros((S, 2))
    for i, (g, ui) in enumerate(zip(grids, u)):
        Wf = g.weight * np.exp(ui)
        Z, R = g.mesh
        n = Wf.sum()
        vz, vz2, vr2 = (Wf * Z).sum() / n, (Wf * Z * Z).sum() / n, (Wf * R * R).sum() / n
        b, a, D = drv.friction[i], drv.accel[i][0], drv.diffusion[i]
        bm = n * (a - b * vz)
        be = np.array([n * (2 * D[0] - 2 * b * vz2 + 2 * a * vz), n * (4 * D[1] - 2 * b * vr2)])
        mres[i] = (coll[i, 0] + bm) / (n * np.sqrt(vz2 + vr2) * b + abs(coll[i, 0]) + 1e-300)
        eres[i] = (coll[i, 1:] + be) / (np.maximum(np.abs([2 * n * D[0], 4 * n * D[1]]),
                                                   gross[i, 1:]) + 1e-300)
    return mres, eres


def _preset(preset, overrides) -> AxisymmetricPreset:
    if isinstance(preset, AxisymmetricPreset):
        p = preset
    elif preset in PRESETS:
        p = PRESETS[preset]
    else:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    res_keys = {k: overrides.pop(k) for k in list(overrides)
                if k in AxisymmetricResolution.__dataclass_fields__}
    if res_keys:
        p = replace(p, resolution=replace(p.resolution, **res_keys))
    for k in list(overrides):
        if k in AxisymmetricPreset.__dataclass_fields__ and overrides[k] is not None:
            v = overrides.pop(k)
            if k == "points":
                v = (int(v),) if np.isscalar(v) else tuple(int(x) for x in v)
            p = replace(p, **{k: v})
    if overrides:
        raise ValueError(f"unknown solver option(s): {', '.join(overrides)}")
    return p


def solve(scene, preset="standard", axis_temperatures=None, forces=None, progress=None,
          **overrides):
    """Steady state of a 3-D scene on axisymmetric grids; returns the dataset (method "grid",
    attribute representation = "axisymmetric"). ``axis_temperatures`` (T_x, T_y, T_z),
    T_x = T_y, and ``forces`` (S x 3, along z) override the scene's fields; ``overrides``: any
    field of ``AxisymmetricPreset`` or ``AxisymmetricResolution``. ``progress``:
    callable(stage, step, residual) or None."""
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
        sol = solve_on(scene, drv, theta, drift, p.sizing_points, p.sizing_c_max,
                       PRESETS["quick"].resolution, start, 1e-3, p.perp_ratio,
                       progress=prog("sizing"))
        calls += sol.result.operator_calls
        theta = np.array([m["temperature_axis"] for m in sol.moments])
        drift = np.array([m["drift"][0] for m in sol.moments])
        if not np.all(np.isfinite(theta)) or np.any(theta <= 0):
            raise ValueError("sizing pass failed: " + sol.result.message)
        start = transfer_start(sol)
    sols = []
    for N in p.points:
        s = solve_on(scene, drv, theta, drift, N, p.c_max, res, start, p.tol, p.perp_ratio,
                     progress=prog(f"N={N}"))
        calls += s.result.operator_calls
        sols.append(s)
        start = transfer_start(s)
    scal = [_scalars(scene, s) for s in sols]
    best, grid_err = richardson(p.points, scal)
    if p.quadrature_check:
        # a full solve (one Newton step from the coarse solution was rejected by the line
        # search on the anisotropic spheres_3d scene and left the estimate at 1e-7 while the
        # quadrature's perpendicular energy moment was off by 2 %)
        sq = solve_on(scene, drv, theta, drift, p.points[0], p.c_max, refined(res),
                      transfer_start(sols[0]), p.tol, p.perp_ratio)
        calls += sq.result.operator_calls
        sq_scal = _scalars(scene, sq)
        quad_err = {k: np.abs(sq_scal[k] - scal[0][k]) for k in best}
    else:
        quad_err = {k: np.zeros_like(np.asarray(v, float)) for k, v in best.items()}
    err = {k: np.sqrt(grid_err[k] ** 2 + quad_err[k] ** 2) for k in best}
    fine = sols[-1]
    mres, eres = balance_residuals(scene, drv, fine.grids, fine.u)
    from .axisymmetric_dataset import axisymmetric_dataset
    return axisymmetric_dataset(scene, drv, p, preset, sols, best, err, grid_err, quad_err,
                                mres, eres, calls, time.perf_counter() - t0)
