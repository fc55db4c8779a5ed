"""Maxwellian closure for the partial temperatures of a driven granular mixture (docs/physics.md#closure).

Inserting Maxwellians at temperatures ``T_i`` into the energy balance gives (Garzo & Dufty,
PRE 60, 5706 (1999); the paper's Eq. (T1T2), corrected as in docs/physics.md):

    zeta_i T_i = C_d sum_j n_j mu_ji sigma_ij^(d-1) (2T_i/m_i + 2T_j/m_j)^(1/2) (1 + alpha_ij)
                 [ T_i - mu_ji (1 + alpha_ij)/2 (T_i + m_i T_j / m_j) ],
    C_d = 4 pi^((d-1)/2) / (d Gamma(d/2)),   mu_ji = m_j / (m_i + m_j),

and the steady state of every species (docs/physics.md#observables)

    F_i(T) = 2 m_i D_i - 2 beta_i T_i - zeta_i T_i = 0,

which is ``2 beta_i (T_b - T_i) = zeta_i T_i`` for recipes 1 and 2 and ``m_i xi_i^2 = zeta_i T_i``
for white noise.  Units: reduced (temperatures in the scene's units, i.e. of ``T_b`` when
``T_b = 1``; ``zeta_i`` in inverse reduced time).

The system is solved in ``u_i = ln T_i`` by a damped Newton method with the analytic Jacobian,
vectorised over parameter points (:func:`closure_temperatures_batch`), started from the better of
two one-temperature estimates; :func:`closure_temperatures` falls back to
``scipy.optimize.root`` if Newton fails.  The residual reported is relative:
``F_i / (|2 m_i D_i| + |2 beta_i T_i| + sum of |terms| of zeta_i T_i)``, so round-off is ~1e-16.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Scene, SceneError

__all__ = ["ClosureResult", "BatchClosureResult", "NoSteadyState", "cooling_terms", "hcs_temperatures",
           "closure_temperatures", "closure_temperatures_batch",
           "scene_arrays"]


class NoSteadyState(SceneError):
    """The scene has no steady state for the closure (e.g. no bath: free cooling)."""


@dataclass(frozen=True)
class ClosureResult:
    """Closure solution: temperatures (S,) in the scene's units, ``temperature_ratio`` T_1/T_2
    (nan if S == 1), ``cooling_rate`` zeta_i (S,), relative ``residual`` (S,)."""

    temperature: np.ndarray
    temperature_ratio: float
    cooling_rate: np.ndarray
    residual: np.ndarray
    iterations: int
    converged: bool
    message: str


@dataclass(frozen=True)
class BatchClosureResult:
    """Vectorised closure over P points: temperature, cooling_rate, residual (P, S);
    converged (P,) bool; iterations (P,) int."""

    temperature: np.ndarray
    cooling_rate: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray

    @property
    def temperature_ratio(self) -> np.ndarray:
        T = self.temperature
        return T[:, 0] / T[:, 1] if T.shape[1] > 1 else np.full(T.shape[0], np.nan)


def _cd(d: int) -> float:
    return 4.0 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))


class _System:
    """Arrays of one batch: all (P, S) or (P, S, S), float64."""

    def __init__(self, masses, diameters, densities, restitution, friction, diffusion, d):
        m = np.atleast_2d(np.asarray(masses, dtype=np.float64))
        P, S = m.shape
        shp = (P, S)
        s = np.broadcast_to(np.asarray(diameters, dtype=np.float64), shp)
        n = np.broadcast_to(np.asarray(densities, dtype=np.float64), shp)
        a = np.asarray(restitution, dtype=np.float64)
        if a.ndim <= 1:  # scalar or one value per point: same alpha for every pair
            a = a.reshape(-1, 1, 1) if a.ndim == 1 else a.reshape(1, 1, 1)
        a = np.broadcast_to(a, (P, S, S))
        self.beta = np.broadcast_to(np.asarray(friction, dtype=np.float64), shp)
        self.power = 2.0 * m * np.broadcast_to(np.asarray(diffusion, dtype=np.float64), shp)
        if d not in (2, 3):
            raise SceneError(f"dimension = {d!r}: allowed values: 2 or 3")
        self.m, self.P, self.S, self.d = m, P, S, d
        sig = 0.5 * (s[:, :, None] + s[:, None, :])
        mu_ji = m[:, None, :] / (m[:, :, None] + m[:, None, :])        # [p, i, j] = m_j/(m_i+m_j)
        self.A = _cd(d) * n[:, None, :] * mu_ji * sig ** (d - 1) * (1.0 + a)
        half = 0.5 * mu_ji * (1.0 + a)
        self.p = 1.0 - half                                              # coefficient of T_i
        self.q = half * m[:, :, None] / m[:, None, :]                    # coefficient of T_j
        self.minv = 1.0 / m

    def terms(self, T):
        """zeta_i T_i (P, S), its absolute-term scale (P, S), and g, h (P, S, S)."""
        Ti, Tj = T[:, :, None], T[:, None, :]
        g = np.sqrt(2.0 * Ti * self.minv[:, :, None] + 2.0 * Tj * self.minv[:, None, :])
        h = Ti * self.p - self.q * Tj
        Q = np.einsum("pij,pij,pij->pi", self.A, g, h)
        scale = np.einsum("pij,pij,pij->pi", self.A, g, np.abs(Ti * self.p) + np.abs(self.q * Tj))
        return Q, scale, g, h

    def residual(self, T):
        """F (P, S), relative residual r (P, S), zeta_i T_i (P, S)."""
        Q, qscale, g, h = self.terms(T)
        F = self.power - 2.0 * self.beta * T - Q
        scale = np.abs(self.power) + 2.0 * self.beta * T + qscale
        return F, F / np.where(scale > 0, scale, 1.0), Q, (g, h, scale)

    def _dterms(self, g, hh, qsign):
        """d/dT_k of sum_j A_ij g_ij hh_ij with hh_ij = p_ij T_i + qsign q_ij T_j: (P, S, S)."""
        gs = np.where(g > 0, g, np.finfo(float).tiny)
        # delta_ik sum_j A_ij [hh_ij/(m_i g_ij) + g_ij p_ij] + A_ik [hh_ik/(m_k g_ik) + qsign g_ik q_ik]
        diag = np.einsum("pij->pi", self.A * (hh * self.minv[:, :, None] / gs + g * self.p))
        off = self.A * (hh * self.minv[:, None, :] / gs + qsign * g * self.q)
        return off + diag[:, :, None] * np.eye(self.S)

    def jacobian_log(self, T, g, h):
        """Jacobian of the relative residual r_i = F_i / scale_i with respect to ln T_k,
        (P, S, S), analytic.  F_i = P_i - 2 beta_i T_i - Q_i, scale_i = P_i + 2 beta_i T_i + Q+_i
        (Q+ is Q with every term taken positive)."""
        eye = np.eye(self.S)
        Ti, Tj = T[:, :, None], T[:, None, :]
        hplus = Ti * self.p + self.q * Tj
        F = self.power - 2.0 * self.beta * T - np.einsum("pij,pij,pij->pi", self.A, g, h)
        sc = self.power + 2.0 * self.beta * T + np.einsum("pij,pij,pij->pi", self.A, g, hplus)
        sc = np.where(sc > 0, sc, 1.0)
        dF = -self._dterms(g, h, -1.0) - 2.0 * self.beta[:, :, None] * eye
        dsc = self._dterms(g, hplus, 1.0) + 2.0 * self.beta[:, :, None] * eye
        dr = dF / sc[:, :, None] - (F / sc ** 2)[:, :, None] * dsc
        return dr * T[:, None, :]


def _cubic_root(K, B, Pw):
    """Positive root t of K t^3 + 2B t^2 - Pw = 0 (K, B >= 0, Pw > 0), vectorised; returns t^2."""
    with np.errstate(divide="ignore", invalid="ignore"):
        hi = np.fmin(np.where(B > 0, np.sqrt(Pw / (2 * B)), np.inf),
                     np.where(K > 0, np.cbrt(Pw / K), np.inf))
    t = np.where(np.isfinite(hi), hi, np.nan)
    for _ in range(200):  # convex increasing: Newton from the right converges monotonically
        f = K * t ** 3 + 2 * B * t ** 2 - Pw
        fp = 3 * K * t ** 2 + 4 * B * t
        step = np.where(fp > 0, f / np.where(fp > 0, fp, 1.0), 0.0)
        t = t - step
        if np.all(~np.isfinite(t) | (np.abs(step) <= 1e-15 * np.abs(t))):
            break
    return t * t


def _starts(sys: _System):
    """Two one-temperature estimates (P, S): a common T from the total energy balance, and each
    species' own balance with all partners at its temperature."""
    K = sys.terms(np.ones((sys.P, sys.S)))[0]                     # zeta_i T_i at T = 1: ~T^(3/2)
    K = np.maximum(K, 0.0)
    n_w = sys.A[:, 0, :] / (sys.A[:, 0, :].sum(axis=1, keepdims=True) + 1e-300)  # ~ n_j weights
    common = _cubic_root((n_w * K).sum(1), (n_w * sys.beta).sum(1), (n_w * sys.power).sum(1))
    own = _cubic_root(K, sys.beta, sys.power)
    return np.repeat(common[:, None], sys.S, axis=1), own


def _rows(sys: _System, idx) -> _System:
    """The sub-system of the points ``idx``."""
    out = object.__new__(_System)
    out.m, out.minv = sys.m[idx], sys.minv[idx]
    out.beta, out.power = sys.beta[idx], sys.power[idx]
    out.A, out.p, out.q = sys.A[idx], sys.p[idx], sys.q[idx]
    out.P, out.S, out.d = len(idx), sys.S, sys.d
    return out


def _newton(sys: _System, T0, tol, max_iter):
    """Damped Newton in u = ln T with backtracking on the max relative residual (vectorised)."""
    u = np.log(T0)
    F, r, Q, (g, h, scale) = sys.residual(np.exp(u))
    merit = np.max(np.abs(r), axis=1)
    iters = np.zeros(sys.P, dtype=int)
    active = merit > tol
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.nonzero(active)[0]
        sub = _rows(sys, idx)
        u0, m0 = u[idx], np.sum(r[idx] ** 2, axis=1)
        J = sub.jacobian_log(np.exp(u0), g[idx], h[idx])
        rhs = -r[idx]
        try:
            du = np.linalg.solve(J, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError:
            du = np.einsum("pij,pj->pi", np.linalg.pinv(J), rhs)
        du = np.where(np.isfinite(du), du, 0.0)
        big = np.max(np.abs(du), axis=1)
        du *= np.minimum(1.0, 3.0 / np.where(big > 0, big, 1.0))[:, None]   # <= e^3 per step
        lam = np.ones(len(idx))
        u_new, pending = u0.copy(), np.ones(len(idx), dtype=bool)
        for _ in range(40):  # backtracking line search
            sel = np.nonzero(pending)[0]
            trial = u0[sel] + lam[sel, None] * du[sel]
            mt = np.sum(_rows(sub, sel).residual(np.exp(trial))[1] ** 2, axis=1)
            ok = np.isfinite(mt) & (mt <= m0[sel] * (1.0 - 1e-4 * lam[sel]))
            u_new[sel[ok]] = trial[ok]
            pending[sel[ok]] = False
            lam[pending] *= 0.5
            if not pending.any():
                break
        u[idx] = u_new
        iters[idx] += 1
        F[idx], r[idx], Q[idx], (g[idx], h[idx], scale[idx]) = sub.residual(np.exp(u_new))
        merit[idx] = np.max(np.abs(r[idx]), axis=1)
        done = (merit[idx] <= tol) | pending | (np.max(np.abs(du), axis=1) < 1e-15)
        active[idx[done]] = False
    return np.exp(u), F, r, Q, merit, iters


def closure_temperatures_batch(masses, diameters, densities, restitution, friction, diffusion,
                               dimension: int = 2, tol: float = 1e-13,
                               max_iter: int = 100) -> BatchClosureResult:
    """Maxwellian-closure temperatures for P parameter points at once (docs/physics.md#closure).

    Arguments broadcast to (P, S): ``masses`` m_i, ``diameters`` s_i, ``densities`` n_i,
    ``friction`` beta_i (1/time), ``diffusion`` D_i (velocity^2/time; recipe 1/2:
    beta_i T_b/m_i, white noise xi_i^2/2); ``restitution`` broadcasts to (P, S, S) (a scalar or
    a (P,) array means one alpha for all pairs).  ``masses`` must be 2-D (P, S) (or 1-D (S,)
    for one point).  Returns a :class:`BatchClosureResult`; ``converged`` is False where the
    max relative residual exceeds ``max(tol, 1e-10)`` or there is no steady state (no input
    power; or white noise without dissipation).
    """
    sys = _System(masses, diameters, densities, restitution, friction, diffusion, dimension)
    ctol = max(tol, 1e-10)
    with np.errstate(all="ignore"):
        T_common, T_own = _starts(sys)
        starts = []
        for T0 in (T_own, T_common):
            bad = ~np.all(np.isfinite(T0) & (T0 > 0), axis=1)
            starts.append(np.where(bad[:, None], 1.0, T0))
        m_own, m_common = (np.max(np.abs(sys.residual(T0)[1]), axis=1) for T0 in starts)
        first = np.where((m_common < m_own)[:, None], starts[1], starts[0])
        second = np.where((m_common < m_own)[:, None], starts[0], starts[1])
        third = np.sqrt(starts[0] * starts[1])
        T, F, r, Q, merit, iters = _newton(sys, first, tol, max_iter)
        for T0 in (second, third):  # multi-start for the (rare) points stuck in a local minimum
            retry = np.nonzero(~(merit <= ctol))[0]
            if retry.size == 0:
                break
            sub = _rows(sys, retry)
            T2, F2, r2, Q2, merit2, it2 = _newton(sub, T0[retry], tol, max_iter)
            iters[retry] += it2
            better = merit2 < merit[retry]
            k = retry[better]
            T[k], F[k], r[k], Q[k], merit[k] = T2[better], F2[better], r2[better], Q2[better], \
                merit2[better]
    no_input = np.all(sys.power <= 0, axis=1)
    converged = (merit <= ctol) & np.all(np.isfinite(T) & (T > 0), axis=1) & ~no_input
    return BatchClosureResult(temperature=T, cooling_rate=Q / T, residual=r,
                              converged=converged, iterations=iters)


def scene_arrays(scene: Scene) -> dict:
    """The closure inputs of a scene as arrays (the keyword arguments of the batch solver)."""
    return {"masses": scene.masses, "diameters": scene.diameters, "densities": scene.densities,
            "restitution": scene.restitution, "friction": scene.friction,
            "diffusion": scene.diffusion, "dimension": scene.dimension}


def _check_scene(scene: Scene) -> None:
    if not scene.bath.driven:
        raise NoSteadyState("bath.recipe = 'none': no steady state (freely cooling, T -> 0); "
                            "the Maxwellian closure needs recipe 1, 2 or 'white_noise'")
    if scene.bath.white_noise and np.all(scene.restitution == 1.0):
        raise NoSteadyState("collisions.restitution = 1 with white noise: no steady state "
                            "(energy grows without bound); allowed range (0, 1) for white noise")


def _scipy_fallback(sys: _System, T0):
    from scipy.optimize import root

    def fun(u):
        return sys.residual(np.exp(u)[None, :])[1][0]

    sol = root(fun, np.log(T0), method="hybr", options={"xtol": 1e-15})
    if not np.max(np.abs(fun(sol.x))) < 1e-10:
        sol2 = root(fun, np.log(T0), method="lm", options={"xtol": 1e-15, "ftol": 1e-15})
        if np.max(np.abs(fun(sol2.x))) < np.max(np.abs(fun(sol.x))):
            sol = sol2
    return np.exp(sol.x), sol


def closure_temperatures(scene: Scene, tol: float = 1e-13, max_iter: int = 100) -> ClosureResult:
    """Solve the Maxwellian closure (docs/physics.md#closure) for every species' temperature of ``scene``.

    Temperatures are in the scene's temperature units (``T_b`` = ``scene.bath.temperature``);
    raises :class:`NoSteadyState` (a :class:`SceneError`) for scenes without a steady state.
    """
    _check_scene(scene)
    args = scene_arrays(scene)
    dim = args.pop("dimension")
    batch = {k: np.asarray(v)[None, ...] for k, v in args.items()}
    res = closure_temperatures_batch(**batch, dimension=dim, tol=tol, max_iter=max_iter)
    T, r = res.temperature[0], res.residual[0]
    iters, conv = int(res.iterations[0]), bool(res.converged[0])
    msg = f"Newton in ln T converged in {iters} iterations" if conv else ""
    if not conv:
        sys = _System(**batch, d=dim)
        T0 = T if np.all(np.isfinite(T) & (T > 0)) else np.full(scene.n_species,
                                                                 scene.bath_temperature)
        with np.errstate(all="ignore"):
            T2, sol = _scipy_fallback(sys, T0)
            r2 = sys.residual(T2[None, :])[1][0]
        if np.all(np.isfinite(r2)) and np.max(np.abs(r2)) < max(tol, 1e-10):
            T, r, conv = T2, r2, True
            msg = f"Newton failed after {iters} iterations; scipy.optimize.root converged"
        else:
            msg = (f"not converged: Newton ({iters} iterations) and scipy.optimize.root "
                   f"({' '.join(str(sol.message).split())}) left max relative residual "
                   f"{np.nanmax(np.abs(r)):.2e}")
        iters += int(getattr(sol, "nfev", 0))
    sys = _System(**batch, d=dim)
    Q = sys.residual(T[None, :])[2][0]
    ratio = float(T[0] / T[1]) if scene.n_species > 1 else float("nan")
    return ClosureResult(temperature=T, temperature_ratio=ratio, cooling_rate=Q / T, residual=r,
                         iterations=iters, converged=conv, message=msg)


def hcs_temperatures(scene: Scene, tol: float = 1e-13) -> ClosureResult:
    """Maxwellian closure of the homogeneous cooling state (``bath.recipe = "none"``,
    docs/physics.md#cooling-state): equal cooling rates zeta_1 = ... = zeta_S of the formula above, with the
    mixture temperature sum_i x_i T_i = T_b fixing the scale (zeta ~ sqrt(T), so the ratios
    do not depend on it). Returns the temperatures at that instant and the common zeta."""
    from scipy.optimize import root

    S = scene.n_species
    x = scene.concentrations
    Tb = scene.bath_temperature

    def zeta(T):
        return cooling_terms(scene, T) / T

    def fun(v):
        T = np.exp(v)
        z = zeta(T)
        return np.concatenate([(z[:-1] - z[-1]) / abs(z[-1]), [x @ T / Tb - 1.0]])

    sol = root(fun, np.zeros(S) + np.log(Tb), method="hybr", options={"xtol": 1e-15})
    T = np.exp(sol.x)
    r = fun(sol.x)
    conv = bool(np.all(np.isfinite(r)) and np.max(np.abs(r)) < max(tol, 1e-10))
    z = zeta(T)
    return ClosureResult(temperature=T, temperature_ratio=float(T[0] / T[1]) if S > 1
                         else float("nan"), cooling_rate=z, residual=r,
                         iterations=int(sol.nfev), converged=conv,
                         message="equal cooling rates (HCS closure)" if conv else
                         f"not converged: {sol.message}")


def cooling_terms(scene: Scene, temperature) -> np.ndarray:
    """``zeta_i T_i`` (S,) of the closure formula at given temperatures (energy/time)."""
    args = scene_arrays(scene)
    dim = args.pop("dimension")
    sys = _System(**{k: np.asarray(v)[None, ...] for k, v in args.items()}, d=dim)
    return sys.terms(np.asarray(temperature, dtype=np.float64)[None, :])[0][0]
