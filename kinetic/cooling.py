"""The homogeneous cooling state (HCS) of an undriven mixture as a steady state on radial grids.

    solve_hcs(scene, preset="standard") -> xarray.Dataset (method "grid", attribute mode "hcs")

Without a bath the gas cools, f_i(v, t) = lambda(t)^(-d) phi_i(v / lambda(t)), and the HCS is the
steady state of the scaled equation (docs/physics.md#cooling-state; Garzo & Dufty, PRE 60, 5706 (1999))

    sum_j J_ij[phi_i, phi_j] + s div_c(c phi_i) = 0,   s = d ln(lambda)/dt = -zeta/2,

with one zeta for all species (equal cooling rates fix T_1/T_2). The scaling term is the
Fokker-Planck drift with friction s and no diffusion (kinetic.relaxation.ScalingDrift, from
kinetic.operators.fokker_planck); s is the value that keeps the discrete energy of phi fixed
(kinetic.relaxation.KineticRate in its cooling frame, at lambda = 1). Unknowns: u_i = ln phi_i.
Newton with the exact Jacobian; per species one dependent row is replaced by the gauge of the
normalisation, and one row of the first species by the energy constraint
sum_i m_i <v^2>_i n_i = d n T_ref (the scaled equation holds for any energy: the HCS is fixed
up to the rescaling v -> lambda v), so the system is regular. The mixture temperature
T = sum_i x_i T_i is T_ref = T_b of the scene; zeta at other T follows zeta ~ sqrt(T).

Pipeline as the grid solver (kinetic.methods.grid): Maxwellian HCS closure start (kinetic.closure.hcs_temperatures) with
the exponential tail continued, a sizing pass, two grids of the preset and Richardson
extrapolation (error = change between the grids). Checks: the exact HCS moment identities

    sum_j int v^p J_ij dv = -(p/2) zeta n_i <v^p>_i,   p = 2, 4

(one species: mu_4 = (d+2)(1+a2) mu_2) with the independent weak-form quadrature, and the tail
f_i ~ exp(-A_i c), A_i = 2 B_1 / zeta*_i, zeta*_i = zeta / (sum_j n_j sigma_ij^(d-1) v_i),
v_i = sqrt(2 T_i / m_i), c = v / v_i (the large-c balance of the loss sum_j n_j sigma_ij^(d-1)
B_1 v phi with the scaling term (zeta/2) v phi'; one species: A = 2 B_1 / zeta*, docs/physics.md#tails).
"""
from __future__ import annotations

import json
import time

import numpy as np

from . import diagnostics as dg
from .dataset import (
    STATUS_FAILED,
    STATUS_NOT_CONVERGED,
    STATUS_OK,
    new_dataset,
    set_status,
    set_var,
)
from .grid.radial import RadialGrid
from .physics import angular_b
from .relax_dataset import add_state_vars
from .relax_rate import KineticRate
from .grid.presets import PRESETS

__all__ = ["hcs_newton", "solve_hcs", "tail_slopes"]


def _check(scene):
    if scene.bath.driven:
        raise ValueError(f"solve_hcs: bath.recipe = {scene.bath.recipe!r}; the homogeneous "
                         "cooling state needs bath.recipe = 'none'")
    if np.all(np.asarray(scene.restitution) == 1.0):
        raise ValueError("solve_hcs: collisions.restitution = 1 everywhere: no cooling "
                         "(the elastic state is a Maxwellian); allowed range (0, 1)")
    if scene.spatial or scene.anisotropic:
        raise ValueError("solve_hcs: homogeneous isotropic scenes only")


def _loss_coefficient(scene):
    """sum_j n_j sigma_ij^(d-1) B_1 (S,): the loss frequency per unit speed at large v."""
    d = scene.dimension
    return angular_b(1, d) * (scene.densities[None, :] * scene.sigma ** (d - 1)).sum(1)


def _guess(scene, grids, T, zeta):
    """Maxwellians at T_i continued beyond the speed where the slopes match by the exponential
    tail exp(-A v), A = 2 K_i / zeta (K_i = _loss_coefficient)."""
    out = []
    K = _loss_coefficient(scene)
    for i, g in enumerate(grids):
        m, v = scene.masses[i], g.nodes
        uM = g.maxwellian_log(scene.densities[i], m, T[i])
        A = 2 * K[i] / max(zeta, 1e-300)
        v_star = A * T[i] / m
        u_star = uM[0] - m * v_star ** 2 / (2 * T[i])
        out.append(np.where(v < v_star, uM, u_star - A * (v - v_star)))
    return out


def _energy(scene, grids, u):
    return sum(m * g.weights @ (np.exp(ui) * g.nodes ** 2) for m, g, ui in
               zip(scene.masses, grids, u))


def hcs_newton(scene, grids, u0, res, tol=1e-10, max_iter=40, progress=None):
    """Newton for the scaled HCS equation on ``grids`` from ``u0`` (module docstring).

    Returns (u, zeta, converged, max relative residual, operator evaluations, steps)."""
    rate = KineticRate(scene, grids, res, comoving=True)
    S = len(grids)
    E0 = scene.dimension * scene.bath_temperature * scene.densities.sum()
    off = rate.off
    N = off[-1]
    y = np.concatenate(rate.normalised(np.concatenate(u0 + [np.zeros(1)])) + [np.zeros(1)])
    # start at the target energy: rescale v -> lambda v (ln f picks up the quadratic shape)
    y = _rescale(scene, rate, y, E0)

    def residual(y, jac):
        r, M = rate.evaluate(y, jac)
        nu = np.concatenate(rate.nu)
        return r[:N] / nu, (M[:N, :N] / nu[:, None] if jac else None), nu

    R, J, _ = residual(y, True)
    merit = float(np.sqrt(np.mean(R ** 2)))
    steps, dt = 0, None
    while np.max(np.abs(R)) >= tol and steps < max_iter:
        A, b = J.copy(), -R
        if dt is not None:
            A -= np.eye(N) / dt
        u = rate.normalised(y)
        f = [np.exp(ui) for ui in u]
        wE_all = []
        for i in range(S):
            rows = slice(off[i], off[i + 1])
            w = grids[i].weights * f[i] / scene.densities[i]
            drop = off[i] + int(np.argmax(grids[i].weights * f[i] * rate.nu[i]))
            A[drop] = 0.0
            A[drop, rows] = w
            b[drop] = 0.0
            e = rate.wE[i] * f[i]
            wE_all.append(e - e.sum() * w)
        order = np.argsort(rate.wE[0] * f[0] * rate.nu[0])[::-1]
        drop0 = next(off[0] + int(k) for k in order
                     if off[0] + int(k) != off[0] + int(np.argmax(grids[0].weights * f[0]
                                                                  * rate.nu[0])))
        A[drop0] = np.concatenate(wE_all)
        b[drop0] = E0 - _energy(scene, grids, u)
        try:
            delta = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            break
        big = np.abs(delta).max()
        lam, accepted = min(1.0, 3.0 / big) if big > 0 else 1.0, False
        for _ in range(8):
            trial = y.copy()
            trial[:N] += np.where(lam * delta >= 0, lam * delta,
                                  np.log(np.maximum(1 + lam * delta, 1e-6)))
            Rt, Jt, _ = residual(trial, True)
            mt = float(np.sqrt(np.mean(Rt ** 2)))
            if np.isfinite(mt) and (mt < merit * (1 - 1e-4 * lam) or np.max(np.abs(Rt)) < tol):
                accepted = True
                break
            lam *= 0.5
        steps += 1
        if not accepted:
            if dt is None:          # Newton stalls: pseudo-transient continuation from here
                dt = 1.0
                continue
            dt *= 0.25
            if dt < 1e-6:
                break
            continue
        if dt is not None:
            dt = dt * min(10.0, max(1.25, merit / mt)) if mt < merit else dt * 0.5
            dt = None if dt > 1e8 else dt
        y, R, J, merit = trial, Rt, Jt, mt
        if progress is not None:
            progress("hcs", steps, float(np.max(np.abs(R))))
    u = rate.normalised(y)
    rate.evaluate(y)
    zeta = -2.0 * rate.last_s
    r = float(np.max(np.abs(R)))
    return u, zeta, bool(r < tol), r, rate.op.calls, steps


def _rescale(scene, rate, y, E0):
    """Move the state to energy E0 by v -> lambda v (interpolating ln f)."""
    u = rate.normalised(y)
    E = _energy(scene, rate.grids, u)
    lam = np.sqrt(E / E0)
    out = [g.log_f(ui, g.nodes * lam) for g, ui in zip(rate.grids, u)]
    return np.concatenate(rate.normalised(np.concatenate(out + [np.zeros(1)])) + [np.zeros(1)])


def tail_slopes(scene, grids, u, T, zeta):
    """(A_predicted, A_fit, A_local) per species in the reduced speed c = v / sqrt(2 T_i/m_i):
    the prediction 2 K_i / zeta, a fit ln f = a + g ln c - A c over the outer 40 % of the grid,
    and the local slope -d ln f/dc at the last node."""
    K = _loss_coefficient(scene)
    pred, fit, local = [], [], []
    for i, (g, ui) in enumerate(zip(grids, u)):
        s = np.sqrt(2 * T[i] / scene.masses[i])
        c = g.nodes / s
        sel = c > 0.6 * c[-1]
        X = np.stack([np.ones(sel.sum()), np.log(c[sel]), -c[sel]], axis=1)
        coef = np.linalg.lstsq(X, ui[sel], rcond=None)[0]
        pred.append(2 * K[i] * s / zeta)
        fit.append(coef[2])
        local.append(-g.dlog_f(ui, np.array([g.nodes[-1]]))[0] * s)
    return np.array(pred), np.array(fit), np.array(local)


def _build(scene, T, c_max, N):
    return [RadialGrid(scene.dimension, N, float(np.sqrt(2 * T[i] / scene.masses[i])),
                       float(c_max[i])) for i in range(scene.n_species)]


def _scalars(scene, grids, u, zeta):
    mom = [dg.moments(g, ui, m) for g, ui, m in zip(grids, u, scene.masses)]
    T = np.array([m.temperature for m in mom])
    out = {"temperature": T, "a2": np.array([m.a2 for m in mom]),
           "a3": np.array([m.a3 for m in mom]), "cooling_rate": np.array(zeta)}
    if scene.n_species >= 2:
        out["temperature_ratio"] = np.array(T[0] / T[1])
    return out, mom


def solve_hcs(scene, preset="standard", progress=None):
    """The homogeneous cooling state of ``scene`` (bath.recipe = 'none'); see the module
    docstring. Temperatures at the instant the mixture temperature equals T_b; the cooling rate
    at that temperature (zeta(T) = zeta(T_b) sqrt(T / T_b))."""
    from threadpoolctl import threadpool_limits

    _check(scene)
    if preset not in PRESETS:
        raise ValueError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    with threadpool_limits(limits=1, user_api="blas"):
        return _solve_hcs(scene, preset, progress)


def _grid_solves(scene, p, progress):
    """The sizing solve and the preset's two grids, each from the previous solution; returns
    the solutions, the grid ends, the operator evaluations, the Newton steps and the closure."""
    from .closure import hcs_temperatures

    cl = hcs_temperatures(scene)
    T, zeta = np.asarray(cl.temperature, float), float(cl.cooling_rate[0])
    c_max = np.full(scene.n_species, 12.0)
    calls, steps_all, sols = 0, [], []
    grids = _build(scene, T, c_max, max(p.sizing_points, 16))
    u = _guess(scene, grids, T, zeta)
    for N in [max(p.sizing_points, 16)] + list(p.points):
        if sols:     # grids scaled to the computed T_i, ending at the tail depth
            g_old, u_old = grids, u
            reach = [dg.depth_speed(g, ui, m, t, p.tail_depth)
                     for g, ui, m, t in zip(g_old, u_old, scene.masses, T)]
            if len(sols) == 1:
                c_max = np.clip(1.05 * np.array(reach), 5.0, 40.0)
            grids = _build(scene, T, c_max, N)
            u = [og.log_f(ui, ng.nodes) for og, ui, ng in zip(g_old, u_old, grids)]
        u, zeta, ok, r, nc, ns = hcs_newton(scene, grids, u, p.resolution,
                                            tol=p.tol if sols else max(p.tol, 1e-7),
                                            progress=progress)
        calls += nc
        steps_all.append(ns)
        sc, mom = _scalars(scene, grids, u, zeta)
        T = sc["temperature"]
        sols.append((grids, u, zeta, ok, r, sc, mom))
    return sols, c_max, calls, steps_all, cl


def _solve_hcs(scene, preset, progress):
    t0 = time.perf_counter()
    p = PRESETS[preset]
    sols, c_max, calls, steps_all, cl = _grid_solves(scene, p, progress)
    (_, _, _, ok1, r1, s1, _), (g2, u2, z2, ok2, r2, s2, mom2) = sols[-2], sols[-1]
    r4 = (p.points[-1] / p.points[-2]) ** 4
    best = {k: s2[k] + (s2[k] - s1[k]) / (r4 - 1.0) for k in s2}
    err = {k: np.abs(s2[k] - s1[k]) for k in s2}
    d = scene.dimension
    coll = dg.collisional_moments(scene, g2, u2, p.resolution)
    e_res = np.array([(coll[i, 0] + z2 * m.density * m.v2) / coll[i, 2]
                      for i, m in enumerate(mom2)])
    f_res = np.array([(coll[i, 1] + 2 * z2 * m.density * m.v4) / coll[i, 3]
                      for i, m in enumerate(mom2)])
    pred, fit, local = tail_slopes(scene, g2, u2, best["temperature"],
                                   float(best["cooling_rate"]))
    status, msgs = STATUS_OK, []
    if not (ok1 and ok2):
        status = STATUS_NOT_CONVERGED
        msgs.append(f"Newton residual {max(r1, r2):.1e} >= tol {p.tol:g}")
    worst = float(np.nanmax(np.abs(np.concatenate([e_res, f_res]))))
    if not np.isfinite(worst) or worst > p.residual_limit:
        status = STATUS_NOT_CONVERGED
        msgs.append(f"HCS moment identities' residual {worst:.1e} > {p.residual_limit:g}")
    if not np.all(np.isfinite(best["temperature"])):
        status = STATUS_FAILED
    ds = new_dataset(scene, "grid")
    add_state_vars(ds, scene, g2, u2)
    for k, v in best.items():
        dims = ("species",) if np.ndim(v) else ()
        if k == "cooling_rate":
            v, e = np.full(scene.n_species, float(v)), np.full(scene.n_species, float(err[k]))
        else:
            e = err[k]
        set_var(ds, k, dims if k != "cooling_rate" else ("species",), v)
        set_var(ds, k + "_error", dims if k != "cooling_rate" else ("species",), e,
                comment="change between the two grids of the preset (Richardson-extrapolated "
                        "value)")
    K = _loss_coefficient(scene)
    vth = np.sqrt(2 * best["temperature"] / scene.masses)
    set_var(ds, "reduced_cooling_rate", "species", float(best["cooling_rate"]) / (K / angular_b(1, d) * vth),
            long_name="zeta*_i = zeta / (sum_j n_j sigma_ij^(d-1) sqrt(2 T_i / m_i))")
    set_var(ds, "tail_slope_predicted", "species", pred,
            long_name="A_i = 2 B_1 / zeta*_i of the exponential tail exp(-A c)")
    set_var(ds, "tail_slope_fit", "species", fit,
            long_name="A of a fit ln f = a + g ln c - A c over the outer 40% of the grid")
    set_var(ds, "tail_slope_local", "species", local,
            long_name="-d ln f / dc at the last grid node")
    set_var(ds, "energy_residual", "species", e_res,
            long_name="HCS identity sum_j int v^2 J_ij = -zeta n_i <v^2>, relative to turnover")
    set_var(ds, "fourth_moment_residual", "species", f_res,
            long_name="HCS identity sum_j int v^4 J_ij = -2 zeta n_i <v^4>, relative to turnover")
    set_var(ds, "iterations", (), calls, long_name="collision-operator evaluations", units="1")
    set_var(ds, "wall_time", (), time.perf_counter() - t0)
    set_status(ds, status, "; ".join(msgs) if msgs else f"converged: residual {r2:.1e}")
    ds.attrs.update({"mode": "hcs", "preset": preset,
                     "closure_temperature": json.dumps(np.asarray(cl.temperature).tolist()),
                     "closure_cooling_rate": float(cl.cooling_rate[0]),
                     "newton_steps": json.dumps(steps_all),
                     "solver_settings": json.dumps({"points": list(p.points), "tol": p.tol,
                                                    "c_max": np.asarray(c_max).tolist()})})
    return ds
