"""Grids, tolerances, start state and output records of the relaxation (kinetic.relaxation):
the grids scaled to each species' temperature and sized to its tail, the regrid test, the
per-node tolerance of ln f, and the observables of one state (docs/physics.md#cooling-state).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import diagnostics as dg
from .grid.radial import RadialGrid
from .relax_rate import KineticRate
from .relax_start import Start


def _grids(scene, theta, c_max, points):
    return [RadialGrid(scene.dimension, points, float(np.sqrt(2 * theta[i] / scene.masses[i])),
                       float(c_max[i])) for i in range(scene.n_species)]


def _c_max(c_depth, p):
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


def _record(scene, rate: KineticRate, y, t, rhs=None) -> _Record:
    """Observables of the state y at time t: one extra operator evaluation for the rates, or
    none when the rate ``rhs`` = dy/dt is given (the linear tail, kinetic.relax_tail; driven
    scenes: Q_i = f_i r_i - A_i f_i, A_i the bath)."""
    d = scene.dimension
    u = rate.normalised(y)
    ell = float(y[-1]) if rate.comoving else 0.0
    lam = np.exp(ell)
    if rhs is None:
        rhs = rate.evaluate(y)[0]
        rate.evals -= 1                       # counted as an output evaluation
        Q = rate.Q
    else:
        Q = [np.exp(ui) * ri - fp.evaluate(ui)[0]
             for ui, ri, fp in zip(u, rate.split(rhs), rate.fp)]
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


def _regrid_reason(scene, rate, y, theta, c_max, p):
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


def _regrid(scene, rate, y, p):
    """New grids scaled to the current temperatures and tails; the state moved onto them."""
    grids, theta, c_max = sized_grids(scene, rate, y, p)
    return grids, theta, c_max, move_state(rate, grids, y)


def sized_grids(scene, rate, y, p):
    """(grids, theta, c_max): grids scaled to the temperatures of the state y and sized to its
    tails."""
    u = rate.normalised(y)
    theta = np.array([dg.moments(g, ui, m).temperature
                      for g, ui, m in zip(rate.grids, u, scene.masses)])
    reach = [dg.depth_speed(g, ui, m, t, p.tail_depth)
             for g, ui, m, t in zip(rate.grids, u, scene.masses, theta)]
    # as the steady solver sizes its grids (1.05 x the depth speed), so that a relaxation
    # that ends at a steady state ends on grids like the steady solver's (a 15 % margin for
    # tails still filling was tried: a quick two-species start then regridded 1648 times in a
    # row at t = 0.28)
    c_max = np.clip(1.05 * np.asarray(reach, float), p.c_min, 40.0)
    return _grids(scene, theta, c_max, p.points), theta, c_max


def move_state(rate, grids, y):
    """The state y of ``rate``'s grids moved onto ``grids``: the normalised ln f interpolated
    at the new nodes (the cooling frame's ell kept)."""
    y_new = [og.log_f(ui, ng.nodes) for og, ui, ng in zip(rate.grids, rate.normalised(y), grids)]
    if rate.comoving:
        y_new.append(np.array([y[-1]]))
    return np.concatenate(y_new)


# ------------------------------------------------------------------ integration
def _atol(scene, rate, y, p):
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


#: slope of the start's tail floor relative to a Maxwellian's at the start's temperature (_initial_y)
FLOOR_SLOPE = 0.25


def _initial_y(scene, start: Start, p, comoving: bool):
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
    L = -np.log(p.tail_depth)
    v_depth = start.depth_speed * np.sqrt(2 * start.temperature / scene.masses)
    for fn, g, vd in zip(start.log_f, grids, v_depth):
        v = lam * g.nodes
        ui = fn(v)
        # the start's tail below f(0) x tail_depth (the depth the grids resolve) is raised to
        # a floor: in ln f the collisions would otherwise fill it from e.g. 1e-80 in a
        # log-singular transient that only extremely small steps resolve. The floor is the
        # Gaussian through that depth at the depth speed v_d with 1/FLOOR_SLOPE times the
        # start's temperature, strictly decreasing and concave: a flat floor (two equal last
        # nodes) sits on the switch of the kernels' extrapolation beyond the grid end
        # (kernels.collision.pad_log: linear while the last step falls, "constant minus tau"
        # once it rises, a jump of the extrapolated ln f between the two), the rate is
        # discontinuous there, Newton fails at every step size and the steps shrink to 1e-15
        # (measured: the undriven one-species relaxation at the quick preset stalled at
        # t = 8e-6, 10^4 steps)
        floor = (fn(np.zeros(1))[0] - L * (1.0 + FLOOR_SLOPE * ((v / vd) ** 2 - 1.0))
                 if np.isfinite(vd) else -np.inf)
        y.append(np.maximum(ui, floor))
    if comoving:
        y.append(np.array([np.log(lam)]))
    return grids, theta, c_max, np.concatenate(y)
