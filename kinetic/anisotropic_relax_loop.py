"""The integration loop of the anisotropic relaxation (kinetic.anisotropic_relax): an explicit
adaptive Runge-Kutta method of scipy (``RK45``, Dormand-Prince 5(4), or ``DOP853``) on f,
stepped by hand; after every step the gauge (mass per species exact, total momentum on its law
where closed, kinetic.anisotropic_relax_rate), per-node tolerances refreshed, the steps landing
on the output times (or, ``CartesianRelaxPreset.dense``, the states there from the method's
dense output, gauged as a step's end: quick from T_k = (0.2, 0.1), (0.4, 0.2) to t = 3 at 101
output times 13 steps, 215 operator calls, 10.8 s CPU against 102 steps, 1226 calls, 60.7 s
landed, within 6.8e-7 relative in T_i,k), early stop at a steady state, Ctrl-C.

Why explicit on f: in ln f the grid's far tail fills in a log-singular transient (d ln f/dt =
G/f - nu with f ~ 1e-20 f_max: stiff, the implicit steps collapse); in f the same transient
is f ~ f0 + G t, a polynomial. The rate's Jacobian in f, measured on paper_default at N = 16
(T_k = (0.2, 0.1), (0.4, 0.2) start, the test quadrature), has |lambda| <= 460 at the start
(the first fill) and <= 9.1 once the tail has filled (t = 5), so the explicit steps are set by
accuracy in the first collision times and by stability (h ~ 0.3) afterwards.

Tolerances (scipy's scale atol_a + rtol |f_a|): atol_a = min(atol max_b w_b / (1 + c_a^6),
tail_rtol f_a), w = f (1 + c^6) and c the node's reduced speed about the drift: the nodes that
carry the moments up to v^6 to atol relative to the bulk, the far tail to the relative error
``tail_rtol``, so that no node is left outside the error control (an unstable tail mode,
a step above the stability limit, is seen while it is small; with a bulk-only absolute
tolerance the tail grew unseen and the run overflowed at t ~ 24).

Failing fast (``CartesianRelaxPreset.min_step``, ``max_rejected``): where the steps collapse
(measured: paper_default from a drifting start at N = 12, the trial steps fall from 8e-8 to
5e-22 within t = 2.2e-7, 75 steps and 11 s CPU before scipy gives up; the ``draft`` preset,
N = 32, 274 s) the run stops at the first trial step below ``min_step`` shortest collision
times tau = 1 / max_i <nu_i> (<nu_i> the mean loss frequency of species i at the start) or at
the ``max_rejected``-th rejected trial step in a row, status 2, the message naming t, the
trial step and the reason. The trial step of a stage evaluation is read off scipy's stage
times t + c_s h (``_Guard``); a trial step shortened to land on an output time is not
counted.

Extrapolation cap: for the first ``low_cap`` collision times (default throughout) the grids'
cap is the low one of kinetic.anisotropic_relax.RelaxGrid; a step lands on the switch, after
which the run integrates the steady solver's equation.

``integrate`` is longer than 80 lines because its step loop (steps, gauge, outputs, early stop,
interrupt and failure handling) shares one set of bookkeeping.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import DOP853, RK45

from .anisotropic_relax_rate import CartesianRate, momentum_law
from .dataset import STATUS_FAILED, STATUS_NOT_CONVERGED, STATUS_OK

__all__ = ["METHODS", "Record", "integrate", "record"]

METHODS = {"RK45": RK45, "DOP853": DOP853}


@dataclass
class Record:
    """Observables of one state (per species unless noted)."""

    t: float
    temperature: np.ndarray          # (S,) mean over the axes
    temperature_axis: np.ndarray     # (S, 2)
    drift: np.ndarray                # (S, 2)
    a2: np.ndarray
    a3: np.ndarray
    mass_residual: np.ndarray
    momentum: np.ndarray             # (2,) total
    momentum_law: np.ndarray         # (2,) exact P*(t) (nan where not closed)
    h_function: float
    f: np.ndarray                    # (S, N, N) f_i / n_i at the nodes


def record(scene, rate: CartesianRate, u, t) -> Record:
    mo = [g.moments(ui, m) for g, ui, m in zip(rate.grids, u, scene.masses)]
    mass = np.array([(g.weight * np.exp(ui).sum() - n) / n
                     for g, ui, n in zip(rate.grids, u, rate.n)])
    H = float(sum(g.weight * (np.exp(ui) * ui).sum() for g, ui in zip(rate.grids, u)))
    law = rate.law(t) if rate.law is not None else np.full(2, np.nan)
    return Record(t, np.array([x["temperature"] for x in mo]),
                  np.array([x["temperature_axis"] for x in mo]),
                  np.array([x["drift"] for x in mo]), np.array([x["a2"] for x in mo]),
                  np.array([x["a3"] for x in mo]), mass, rate.momentum(u), np.asarray(law),
                  H, np.array([np.exp(ui) / n for ui, n in zip(u, rate.n)]))


def _atol(rate, f, p):
    """Per-node absolute tolerance on f (module docstring)."""
    out = []
    for g, fi, ui, m in zip(rate.grids, rate.split(f), rate.log_f(f), rate.m):
        mo = g.moments(ui, m)
        X, Y = g.mesh
        c2 = m * ((X - mo["drift"][0]) ** 2 + (Y - mo["drift"][1]) ** 2) / (2 * mo["temperature"])
        w = 1.0 + c2 ** 3
        out.append(np.minimum(p.atol * np.max(fi * w) / w, p.tail_rtol * fi).ravel())
    return np.concatenate(out)


class StepCollapse(RuntimeError):
    """The steps have collapsed (module docstring: failing fast)."""


class _Guard:
    """The rate as the solver calls it, with the fail-fast checks of the module docstring.

    Within one ``solver.step()`` (``begin`` sets its start time), the j-th call (0-based) is
    stage s = j mod n_stages + 1 of try j // n_stages (scipy's ``rk_step``: stages 1 ..
    n_stages - 1 at t + C[s] h, then f at t + h), so the trial step is (t_call - t) / C[s]."""

    def __init__(self, rate, n_stages, C):
        self.rate, self.n, self.C = rate, int(n_stages), np.asarray(C, float)
        self.solver, self.t0, self.calls = None, 0.0, 0
        self.min_step, self.max_rejected, self.tau = 0.0, 1 << 30, np.nan

    def begin(self, solver, min_step, max_rejected, tau):
        self.solver, self.min_step, self.max_rejected, self.tau = (solver, min_step,
                                                                   max_rejected, tau)
        self.t0, self.calls = float(solver.t), 0

    def __call__(self, t, f):
        if self.solver is not None:
            j, self.calls = self.calls, self.calls + 1
            s = j % self.n + 1
            h = (float(t) - self.t0) / (self.C[s] if s < self.n else 1.0)
            left = abs(self.solver.t_bound - self.t0)
            if j // self.n >= self.max_rejected:
                raise StepCollapse(f"steps collapsed: {self.max_rejected} rejected trial steps "
                                   f"in a row, the last {h:.3g}")
            if abs(h) < self.min_step and abs(h) < left * (1 - 1e-9):
                raise StepCollapse(
                    f"steps collapsed: trial step {h:.3g} below {self.min_step / self.tau:.3g}"
                    f" of the shortest collision time {self.tau:.3g}")
        return self.rate(t, f)


def _collision_time(rate, f):
    """tau = 1 / max_i <nu_i>, <nu_i> the loss frequency of species i averaged over f_i (nu of
    the rate's last evaluation)."""
    nus = [float((np.asarray(nu).ravel() * fi).sum() / fi.sum())
           for nu, fi in zip(rate.nu, np.split(f, rate.off[1:-1]))]
    return 1.0 / max(nus)


def _state(rate, f, t):
    """The gauged f at t and its ln f per species; ValueError where f is not positive or the
    gauge fails."""
    if not (np.all(np.isfinite(f)) and np.all(f > 0)):
        raise ValueError(f"a state with f <= 0 or non-finite f at t = {t:.6g}")
    g = rate.gauged(f, t)
    if g is None or not np.all(np.isfinite(g)):
        raise ValueError(f"no finite gauged state at t = {t:.6g}")
    return g, rate.log_f(g)


def integrate(scene, drv, grids, u0, t_end, out_times, p, preset_name, progress, steady_tol,
              t0):
    """The relaxation from ln f ``u0`` (flattened over the species) on ``grids`` (arguments
    checked by kinetic.anisotropic_relax.relax); the dataset."""
    from .anisotropic_relax_dataset import relax_dataset

    cpu0 = time.process_time()
    rate = CartesianRate(scene, drv, grids, p.resolution)
    u_start = rate.physical(np.asarray(u0, float), 0.0)       # the mass exact
    rate.law = momentum_law(scene, drv, rate.momentum(u_start))
    f, u = _state(rate, np.concatenate([np.exp(ui).ravel() for ui in u_start]), 0.0)
    records, stats = [], {"method": p.method, "steps": 0, "evals": 0, "rejected": 0,
                          "max_mass_projection": 0.0, "max_momentum_projection": 0.0}
    status, message, t = STATUS_OK, "", 0.0
    pending = [float(x) for x in out_times if x > 0.0]
    try:
        if out_times[0] == 0.0:
            records.append(record(scene, rate, u, 0.0))
        # the steps land on the output times: t_bound is the next one
        cls = METHODS[p.method]
        guard = _Guard(rate, cls.n_stages, cls.C)
        solver = cls(guard, 0.0, f, pending[0] if pending else t_end, rtol=p.rtol,
                     atol=_atol(rate, f, p))
        tau = _collision_time(rate, f)      # nu of the solver's start-up calls, at and near f(0)
        stats["collision_time"] = tau
        capped = [g for g in rate.grids if getattr(g, "low_cap", False)]
        t_cap = p.low_cap * tau if capped else 0.0

        def bound(t):                       # the next output time or the end of the low cap
            b = pending[0] if pending and not p.dense else t_end
            return min(b, t_cap) if t < t_cap else b
        solver.t_bound = bound(0.0)
        while True:
            calls = rate.evals
            guard.begin(solver, p.min_step * tau, p.max_rejected, tau)
            msg = solver.step()
            if solver.status == "failed":
                raise RuntimeError(msg or "step failed")
            stats["steps"] += 1
            stats["rejected"] += (rate.evals - calls) // solver.n_stages - 1
            t, raw = float(solver.t), solver.y
            f, u = _state(rate, raw, t)
            _projections(stats, rate, raw, f)
            if p.dense and pending and pending[0] < t:
                records += _dense_records(scene, rate, solver, guard, pending, t, stats)
            solver.y = f
            if capped and t >= t_cap:         # the steady solver's equation from here on
                for g in capped:
                    g.set_low_cap(False)
                capped = []
                solver.f = rate(t, f)
                stats["low_cap_until"] = t
            if pending and t >= pending[0]:
                records.append(record(scene, rate, u, t))
                pending.pop(0)
            if progress is not None:
                progress(t, t_end, np.array([g.moments(ui, m)["temperature"]
                                             for g, ui, m in zip(rate.grids, u, rate.m)]))
            if steady_tol is not None and rate.relative_rate(solver.f, f) < steady_tol:
                message = f"steady: max |df/dt| / (nu f) < {steady_tol:g} at t = {t:.6g}"
                break
            if t >= t_end:
                break
            if solver.status == "finished":       # on a bound: on to the next
                solver.t_bound = bound(t)
                solver.status = "running"
            solver.atol = _atol(rate, f, p)
    except KeyboardInterrupt:
        status, message = STATUS_NOT_CONVERGED, f"interrupted at t = {t:.6g} of {t_end:g}"
    except (RuntimeError, ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
        status, message = STATUS_FAILED, f"integration failed at t = {t:.6g}: {exc}"
    if not records or records[-1].t < t:
        records.append(record(scene, rate, u, t))
    stats["evals"] = rate.evals
    stats["cpu_time"] = time.process_time() - cpu0
    if not message:
        message = f"reached t = {t:.6g}"
    return relax_dataset(scene, drv, rate, u, records, stats, status, message, p, preset_name,
                         time.perf_counter() - t0)


def _dense_records(scene, rate, solver, guard, pending, t, stats):
    """Records at the output times inside the last step, t_old < t_out < t, from the method's
    dense output (DOP853: 3 operator calls, RK45: none), each gauged as a step's end (mass exact,
    momentum on its law). A node where the interpolant is not positive (a far-tail node) takes
    ln f interpolated linearly between the step's ends instead (``dense_tail_nodes``)."""
    guard.solver = None                 # the dense output's stages are no trial steps
    try:
        sol = solver.dense_output()
    finally:
        guard.solver = solver
    y0, y1, t0 = solver.y_old, solver.y, solver.t_old
    out = []
    while pending and pending[0] < t:
        tp = pending.pop(0)
        fi = np.asarray(sol(tp), float)
        bad = ~(np.isfinite(fi) & (fi > 0))
        if np.any(bad):
            w = (tp - t0) / (t - t0)
            fi[bad] = np.exp((1 - w) * np.log(y0[bad]) + w * np.log(y1[bad]))
            stats["dense_tail_nodes"] = stats.get("dense_tail_nodes", 0) + int(bad.sum())
        _, ui = _state(rate, fi, tp)
        out.append(record(scene, rate, ui, tp))
        stats["dense_outputs"] = stats.get("dense_outputs", 0) + 1
    return out


def _projections(stats, rate, raw, f):
    """The largest relative mass change and momentum change the gauge has made (the
    integrator's error on the invariants, round-off where they are linear)."""
    for g, a, b, n in zip(rate.grids, rate.split(raw), rate.split(f), rate.n):
        d = abs(g.weight * (a.sum() - b.sum())) / n
        stats["max_mass_projection"] = max(stats["max_mass_projection"], float(d))
    dP = rate.momentum(rate.log_f(raw)) - rate.momentum(rate.log_f(f))
    stats["max_momentum_projection"] = max(stats["max_momentum_projection"],
                                           float(np.max(np.abs(dP))))
