"""Implicit time steps for the anisotropic relaxation (kinetic.anisotropic_relax, d = 2 Cartesian
grids), solved by the steady solver's own Newton-Krylov (kinetic.solvers.newton_krylov).

One step from t_n to t_n+1 = t_n + h solves, for the unknowns u_i = ln f_i at t_n+1, the
steady residual with the time derivative added (variable-step BDF2 in f; backward Euler on the
first step):

    R_i = (sum_j J_ij + FP_i - (a0 f_i - b_i) / h) / (nu_i f_i) + (sum W f_i - n_i) / n_i,

    BDF2, omega = h_n / h_n-1:  a0 = (1 + 2 omega) / (1 + omega),
                                b = (1 + omega) f^n - omega^2 / (1 + omega) f^n-1,

divided by nu_i f_i as the steady residual is (kinetic.solvers.newton_krylov.Problem), with the
steady residual's mass term. Collisions and bath conserve the mass per species exactly, and
sum W b_i = a0 n_i, so the converged step has sum W f_i = n_i; the state is renormalised to
the exact mass after every step (a shift of ln f by the Newton tolerance's remainder). The
total momentum obeys the BDF2 discretisation of dP/dt = sum_i n_i F_i - beta P (the bath's
exact identity), i.e. the friction law to the step's local error; where the law is closed
(equal frictions, kinetic.anisotropic_relax_rate.momentum_law) each step's state is then
projected onto the exact law by the maximum-entropy gauge (ln f_i + m_i lambda . v + a_i), and
the largest momentum defect removed that way is reported (``momentum_projection``).

Where f falls by a large factor within a step (a tail node emptying), b can turn negative and
the step equation has no positive solution: b_i is limited to at least ``history_floor`` times
min(f^n, f^n-1) there and the limited history rescaled to sum W b_i = a0 n_i (mass still
exact; the limited nodes lie far in the tail and are counted in ``limited_nodes``).

Preconditioner: the steady one (the local Jacobian, -diag(gain / (nu f)) + diag(1/nu) dP/du,
SuperLU per species) with the time term's -a0 / (h nu) on the diagonal: for small steps it is
nearly exact and GMRES converges in one or two products.

Step size: local error estimate from the difference between the step's solution and the
polynomial predictor through the last k + 1 states (k the order), scaled by the ratio of the two
methods' error constants for the actual step sizes (computed for the cubic (quadratic for
backward Euler) exactly, ``_error_ratio``); error norm per species, in f:
max(max_a |e_a| / f_max, sum_a W |e_a| (1 + c_a^2) / (n (1 + <c^2>))) / ``tol``, c the reduced
speed about the start of the step's drift: the nodes that carry the moments, not the far tail
(whose ln f the relative residual still solves to the Newton tolerance). A step is rejected
when that error exceeds 1 or Newton's iteration fails (h x 1/4). The steps land on the output
times exactly.

Step solver (``solve_step``): Newton's iteration with GMRES on finite-difference products and
the preconditioner above, steps in ln f (growth capped at 5 e-folds) or, ``f_step``, in f.

Status (paper_default, the test quadrature): from a 2 % anisotropic, drifting perturbation of
the discrete steady state (N = 12) to t = 20 in 30 steps (2 rejected), 723 operator calls,
12 s CPU; T_i,k to 1e-7 of the steady solve, mass to round-off, momentum on its law (largest
defect removed by the projection 5.5e-5 of P = 0.019). From the Maxwellians at
T_k = (0.2, 0.1), (0.4, 0.2) (N = 16), on grids with their own cap, the first step does not
converge for any h in [1e-4, 1]: after the local start the relative residual stays at
1e2-1e4 on 250-500 tail nodes (the edge nodes' gain grows with the edge through the
operators' extrapolation beyond the grid). On the grids of the relaxation (kinetic.anisotropic_relax.RelaxGrid, the
extrapolation capped at the lowest boundary value) the first step converges: from that start
at N = 16 (quick's quadrature) to t = 3 51 steps (7 rejected by Newton failures), 1289 operator
calls, 66.9 s CPU, T_i,k within 1e-4 of DOP853's 218 calls, 11.8 s; from the anisotropic
bath's (1.5, 0.5) default start at N = 32 with tol 1e-3 steps of 0.01-0.05 (t = 0.44 after 652
calls, 157 s). Not used by ``relax``: it costs more operator calls than the explicit steps.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import LinearOperator, splu

from .anisotropic_implicit_bdf import coefficients as _coefficients
from .anisotropic_implicit_bdf import error_ratio as _error_ratio
from .anisotropic_implicit_bdf import lagrange_at as _lagrange_at
from .solvers.newton_krylov import Problem, gmres_right

__all__ = ["ImplicitSettings", "StepProblem", "integrate_implicit"]


@dataclass(frozen=True)
class ImplicitSettings:
    """``tol``: local error per step (norm of the module docstring); ``newton_tol``: the
    steps' max relative residual; ``first_step``: in mean collision times; ``max_growth``:
    step growth per step; ``history_floor``: the limit of b (module docstring)."""

    tol: float = 1e-4
    newton_tol: float = 1e-7
    first_step: float = 0.01
    max_growth: float = 3.0
    history_floor: float = 0.1
    max_newton: int = 12
    max_steps: int = 5000
    local_sweeps: int = 2


class StepProblem(Problem):
    """The steady Problem with the implicit step's time derivative (module docstring)."""

    def __init__(self, scene, grids, op, fps):
        super().__init__(scene, grids, op, fps)
        self.a0, self.h, self.b = 1.0, 1.0, None
        self.last_nu = None
        self.s = [0.0] * len(grids)

    def set_step(self, a0, h, b, floor=0.0):
        """The step's a0, h and history term b (per species); the residual's rows divided by
        nu (f + s) with s = floor x max b / a0 (0: the steady solver's relative residual)."""
        self.a0, self.h, self.b = float(a0), float(h), [np.asarray(x, float) for x in b]
        self.s = [floor * float(np.max(x)) / self.a0 for x in self.b]

    def residual(self, x):
        u = self.split(x)
        Q, nu, gain = self.op.evaluate(u)
        self.last_nu = nu       # the last call is at the state the step solver returns
        R = []
        for i, ui in enumerate(u):
            f = np.exp(ui)
            mass = (self.grids[i].weight * f.sum() - self.n[i]) / self.n[i]
            dfdt = (self.a0 * f - self.b[i]) / self.h
            R.append(((Q[i] + self.fps[i].evaluate(ui) - dfdt) / (nu[i] * (f + self.s[i]))
                      + mass).ravel())
        return np.concatenate(R), (nu, gain)

    def preconditioner(self, x, aux, shift=0.0):
        """The local Jacobian of the weighted residual R = N / (nu (f + s)), N = gain - nu f
        - (a0 f - b) / h + P f (P = FP / f): gain and nu at fixed partner values,
        [(P - nu - a0 / h) f s - (gain + b / h) f] / (nu (f + s)^2) on the diagonal and
        f / (nu (f + s)) dP/du (the Fokker-Planck cross); s = 0 and b = 0, 1/h = 0: the steady
        preconditioner."""
        nu, gain = aux
        lus = []
        for i, ui in enumerate(self.split(x)):
            f = np.exp(ui).ravel()
            s, n_, g_, b_ = self.s[i], nu[i].ravel(), gain[i].ravel(), self.b[i].ravel()
            P = (self.fps[i].evaluate(ui)).ravel() / f
            w = f / (f + s)
            d = ((P - n_ - self.a0 / self.h) * f * s - (g_ + b_ / self.h) * f) / (
                n_ * (f + s) ** 2) - shift
            J = sp.diags(w / n_) @ self.fps[i].rate_jacobian(ui) + sp.diags(d)
            lus.append(splu(J.tocsc()))

        def apply(r):
            return np.concatenate([lu.solve(r[self.off[i]:self.off[i + 1]])
                                   for i, lu in enumerate(lus)])
        N = self.off[-1]
        return LinearOperator((N, N), matvec=apply)


def _renormalise(grids, u, n):
    return [ui + np.log(ni / (g.weight * np.exp(ui).sum())) for g, ui, ni in zip(grids, u, n)]


def _error_norm(grids, masses, n, e, f_ref, u_ref):
    out = 0.0
    for g, ei, fi, ui, m, ni in zip(grids, e, f_ref, u_ref, masses, n):
        mo = g.moments(ui, m)
        X, Y = g.mesh
        c2 = m * ((X - mo["drift"][0]) ** 2 + (Y - mo["drift"][1]) ** 2) / (2 * mo["temperature"])
        mean_c2 = g.weight * (fi * c2).sum() / ni
        out = max(out, float(np.max(np.abs(ei)) / fi.max()),
                  float(g.weight * (np.abs(ei) * (1 + c2)).sum() / (ni * (1 + mean_c2))))
    return out


def _project(rate, u, t):
    """u on the exact momentum law at t (masses exact): (u, |P - P*| before the projection)."""
    target = rate.law(t)
    before = float(np.max(np.abs(rate.momentum(u) - target)))
    for lam0 in (rate.lam, np.zeros(2)):
        uu, lam, ok = rate._gauge_momentum(u, target, np.array(lam0, float))
        if ok:
            rate.lam = lam
            return uu, before
    raise RuntimeError("no momentum multiplier found")


def _rate_at(rate, u):
    """(Q + FP per species, nu): one operator call."""
    Q, nu, _ = rate.op.evaluate(u)
    return [Qi + fp.evaluate(ui) for Qi, fp, ui in zip(Q, rate.fps, u)], nu


def integrate_implicit(rate, y0, t_end, out_times, s: ImplicitSettings, record, progress=None,
                       steady_tol=None):
    """Implicit relaxation on ``rate``'s grids and operators (a CartesianRate: its ``op``,
    ``fps``, ``law``, momentum gauge) from the state ``y0`` (ln f, concatenated).

    Returns (records, u, t, stats, status, message), status 0 (done), 1 (interrupted),
    2 (failed); ``record(u, t)`` makes one output record. ``steady_tol``: stop once
    max |d f/dt| / (nu f) of the last step is below it."""
    cpu0 = time.process_time()
    grids, n = rate.grids, rate.n
    prob = StepProblem(rate.scene, grids, rate.op, rate.fps)
    calls0 = rate.op.calls
    u = _renormalise(grids, rate.split(np.asarray(y0, float)), n)
    if rate.law is not None:
        u = _project(rate, u, 0.0)[0]
    hist_t, hist_u = [0.0], [u]
    records, k_out = [], 0
    stats = {"steps": 0, "rejected": 0, "newton_failures": 0, "newton_steps": 0,
             "linear_iterations": 0, "limited_nodes": 0, "momentum_projection": 0.0}
    t, status, message = 0.0, 0, ""
    if out_times[0] == 0.0:
        records.append(record(u, 0.0))
        k_out = 1
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            rate0, nu0 = _rate_at(rate, u)
        h = s.first_step / max(float(np.max(x)) for x in nu0)
        while t < t_end * (1 - 1e-12):
            if stats["steps"] + stats["rejected"] >= s.max_steps:
                raise RuntimeError(f"more than {s.max_steps} steps")
            t_next = out_times[k_out] if k_out < out_times.size else t_end
            land = t + h >= t_next - 1e-9 * max(t_next, 1.0)
            t_new = t_next if land else t + h
            h_try = t_new - t
            step = _one_step(prob, rate, hist_t, hist_u, t_new, s, stats, rate0)
            if step is None:
                stats["rejected"] += 1
                h = 0.25 * h_try
                if h < 1e-12 * max(t_end, 1.0):
                    raise RuntimeError(f"step size underflow at t = {t:.6g}")
                continue
            u_new, err, order, steady = step
            fac = 0.9 * err ** (-1.0 / (order + 1)) if err > 0 else s.max_growth
            if err > 1.0:
                stats["rejected"] += 1
                h = h_try * max(0.2, min(0.9, fac))
                continue
            stats["steps"] += 1
            t, u = t_new, u_new
            hist_t, hist_u = (hist_t + [t])[-3:], (hist_u + [u])[-3:]
            if land and k_out < out_times.size:
                records.append(record(u, t))
                k_out += 1
            h = h_try * min(s.max_growth, max(0.2, fac))
            if progress is not None:
                progress(t, t_end, np.array([g.moments(ui, m)["temperature"]
                                             for g, ui, m in zip(grids, u, rate.m)]))
            if steady_tol is not None and steady < steady_tol:
                message = f"steady: max |d f/dt| / (nu f) < {steady_tol:g} at t = {t:.6g}"
                break
    except KeyboardInterrupt:
        status, message = 1, f"interrupted at t = {t:.6g} of {t_end:g}"
    except (RuntimeError, np.linalg.LinAlgError, FloatingPointError) as exc:
        status, message = 2, f"integration failed at t = {t:.6g}: {exc}"
    if not records or records[-1].t < t:
        records.append(record(u, t))
    stats["evals"] = rate.op.calls - calls0
    stats["cpu_time"] = time.process_time() - cpu0
    if not message:
        message = f"reached t = {t:.6g}"
    return records, u, t, stats, status, message


def _history(prob, rate, hist_t, hist_u, t_new, s, stats):
    """Order, (a0, b) of the step and the predictor's points (module docstring)."""
    grids, n = rate.grids, rate.n
    order = min(2, len(hist_t) - 1) if len(hist_t) > 1 else 1
    ts = hist_t[-(order + 1):] if len(hist_t) > 1 else hist_t
    hist = ts[1:] if len(hist_t) > 1 else ts
    a0, c = _coefficients(hist, t_new)
    fs = [[np.exp(x) for x in uu] for uu in hist_u[-len(hist):]]
    b = []
    for i, g in enumerate(grids):
        bi = sum(cj * f[i] for cj, f in zip(c, fs))
        floor = s.history_floor * np.minimum.reduce([f[i] for f in fs])
        low = bi < floor
        if np.any(low):
            stats["limited_nodes"] += int(low.sum())
            bi = np.where(low, floor, bi)
            bi *= a0 * n[i] / (g.weight * bi.sum())
        b.append(bi)
    return order, ts, a0, b


def solve_step(prob, guess, tol, max_it=12, eta=1e-2, floor=1e-2, f_step=True):
    """Newton's iteration for one step (``prob.residual`` = 0 from ``guess``, lists of ln f):
    GMRES on finite-difference products with the step's preconditioner
    (kinetic.solvers.newton_krylov.gmres_right), the correction applied as Newton's step in f,
    f <- f max(1 + lambda d, floor) (d the relative correction), halved lambda until the RMS
    residual falls. In f the tail nodes' equations are nearly linear (a node that must rise by
    tens of e-folds does so in one iteration; in ln f each iteration gains about one e-fold,
    R = c - A exp(-u)). Returns (list of ln f, converged, iterations, linear iterations)."""
    x = np.concatenate([np.asarray(u, float).ravel() for u in guess])
    R, aux = prob.residual(x)
    rms = float(np.sqrt(np.mean(R * R)))
    lin = 0
    for k in range(max_it + 1):
        if not np.isfinite(rms):
            return prob.split(x), False, k, lin
        if float(np.abs(R).max()) < tol:
            return prob.split(x), True, k, lin
        if k == max_it:
            break
        M = prob.preconditioner(x, aux)
        scale = 1e-7 * (1.0 + np.sqrt(np.mean(x * x)))

        def jv(v, x=x, R=R):
            nv = np.sqrt(np.mean(v * v))
            if nv == 0:
                return np.zeros_like(v)
            e = scale / nv
            return (prob.residual(x + e * v)[0] - R) / e
        d, its = gmres_right(LinearOperator((x.size, x.size), matvec=jv), -R, M, eta)
        lin += its
        d = np.nan_to_num(d, nan=0.0)
        lam = 1.0
        for _ in range(6):
            trial = x + (np.log(np.maximum(1.0 + lam * d, floor)) if f_step else
                         np.where(d >= 0, np.minimum(lam * d, 5.0),
                                  np.log(np.maximum(1.0 + lam * d, floor))))
            Rt, auxt = prob.residual(trial)
            rmst = float(np.sqrt(np.mean(Rt * Rt)))
            if np.isfinite(rmst) and rmst < rms:
                break
            lam *= 0.5
        else:
            return prob.split(x), False, k, lin
        x, R, aux, rms = trial, Rt, auxt, rmst
    return prob.split(x), False, max_it, lin


def _local_start(prob, rate, guess, a0, h, b, sweeps, stats):
    """Newton's start with every node that moves by more than an e-fold within the step set to
    its local implicit value, f = (b + h gain) / (a0 + h nu) (gain and nu at the current guess,
    the bath's term left out), ``sweeps`` times: the tail nodes that fill (or empty) by many
    e-folds in one step. Without it Newton's iteration on the relative residual gains one e-fold
    per iteration at a node that must rise (R = c - A exp(-u))."""
    u = [np.asarray(x, float) for x in guess]
    for _ in range(sweeps):
        _, nu, gain = rate.op.evaluate(u)
        out = []
        for ui, gi, ni, bi in zip(u, gain, nu, b):
            loc = np.log(np.maximum(bi + h * np.maximum(gi, 0.0), 1e-300)) - np.log(a0 + h * ni)
            far = np.abs(loc - ui) > 1.0
            stats["local_nodes"] = stats.get("local_nodes", 0) + int(far.sum())
            out.append(np.where(far, loc, ui))
        u = out
    return u


def _one_step(prob, rate, hist_t, hist_u, t_new, s, stats, rate0):
    """(u_new, error norm, order, steady measure) or None where Newton's iteration fails."""
    grids, n = rate.grids, rate.n
    order, ts, a0, b = _history(prob, rate, hist_t, hist_u, t_new, s, stats)
    h = t_new - hist_t[-1]
    prob.set_step(a0, h, b)
    if len(hist_u) >= 2:        # start: ln f extrapolated linearly from the last two states
        w = h / (hist_t[-1] - hist_t[-2])
        guess = [a + np.clip(w * (a - z), -2.0, 2.0) for a, z in zip(hist_u[-1], hist_u[-2])]
    else:
        guess = hist_u[-1]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        guess = _local_start(prob, rate, guess, a0, h, b, s.local_sweeps, stats)
        ur, conv, its, lin = solve_step(prob, guess, s.newton_tol, max_it=s.max_newton,
                                        f_step=False)
    stats["newton_steps"] += its
    stats["linear_iterations"] += lin
    if not conv or not all(np.all(np.isfinite(x)) for x in ur):
        stats["newton_failures"] += 1
        return None
    u_new = _renormalise(grids, [np.asarray(x, float) for x in ur], n)
    f_new = [np.exp(x) for x in u_new]
    steady = max(float(np.max(np.abs(a0 * f - bi) / (h * nu * f)))
                 for f, bi, nu in zip(f_new, b, prob.last_nu))
    if rate.law is not None:
        u_new, dP = _project(rate, u_new, t_new)
        stats["momentum_projection"] = max(stats["momentum_projection"], dP)
        f_new = [np.exp(x) for x in u_new]
    if len(hist_t) == 1:
        # first step (backward Euler): predictor f + h rate at the start (explicit Euler),
        # whose error is minus backward Euler's: the local error is half the difference
        pred = [np.exp(x) + h * r0 for x, r0 in zip(hist_u[-1], rate0)]
        ratio = 0.5
    else:
        wts = _lagrange_at(ts, t_new)
        pred = [sum(wj * np.exp(uu[i]) for wj, uu in zip(wts, hist_u[-len(ts):]))
                for i in range(len(grids))]
        ratio = _error_ratio(ts, t_new)
    e = [ratio * (a - p) for a, p in zip(f_new, pred)]
    return u_new, _error_norm(grids, rate.m, n, e, f_new, u_new) / s.tol, order, steady
