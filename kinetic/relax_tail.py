"""The late approach of a driven relaxation to its steady state, solved by linearisation.

Near the steady state u* of the discrete equation (y = ln f on the current grids,
kinetic.relax_rate.KineticRate), the rate is r(y) = J* (y - u*) + rho(y), J* = dr/dy at u*,
with a remainder rho = O(|y - u*|^2). Once rho is below the integrator's tolerance, the rest of
the relaxation is the linear one,

    y(t) = u* + expm(J* (t - t_s)) (y(t_s) - u*),          dy/dt = J* (y(t) - u*),

exact for every later t: an exponential approach that an error-controlled BDF would otherwise
follow in ~50 steps of growing size (paper_default, standard: 40 steps and 150 evaluations from
t = 5 to 14). u* comes from the steady solver's Newton iteration (kinetic.solvers.steady) started
at y(t_s), on the same grids and operators: a few Jacobians.

Error control: the remainder enters the linear solution through sum over s of
expm(J* (t - s)) rho(s) ds, and |rho(s)| <= |rho(t_s)| (it decays twice as fast as y - u*), so
its error is at most |rho(t_s)| / lambda_1 per node, lambda_1 the slowest decay rate of J* (the
gauge directions, one per species, have eigenvalue 0 and are left out). The tail is accepted
when that bound, in units of the integrator's per-node tolerance, has an RMS (the BDF's error
norm) below 1/2, all other eigenvalues of J* have negative real parts, and Newton converged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

__all__ = ["LinearTail", "linear_tail"]


@dataclass
class LinearTail:
    """y(t) = y_star + expm(J (t - t0)) delta0 for t >= t0 (module docstring)."""

    t0: float
    y_star: np.ndarray
    J: np.ndarray
    delta0: np.ndarray
    slowest_rate: float
    error_estimate: float
    newton_steps: int
    operator_calls: int

    def states(self, times):
        """(y, dy/dt) at the sorted ``times`` (>= t0); one matrix exponential per distinct
        interval between consecutive times."""
        cache, out = {}, []
        d, t_prev = self.delta0, self.t0
        for t in times:
            dt = float(t) - t_prev
            key = round(dt, 12)
            if key not in cache:
                cache[key] = expm(self.J * dt)
            d = cache[key] @ d
            t_prev = float(t)
            out.append((self.y_star + d, self.J @ d))
        return out


def linear_tail(rate, y, t, atol, tol=1e-12, max_newton=8):
    """(tail, operator evaluations spent, remainder bound or None): the linear tail from the state ``y`` at time ``t``
    (driven scenes), or None when the remainder bound exceeds the tolerance ``atol`` (per node,
    on ln f) or Newton fails. The steady solver's evaluations (all with the Jacobian) are not
    counted by ``rate``; the caller adds them."""
    from .solvers.steady import SteadySolver

    if rate.comoving:
        return None, 0, None
    u = rate.normalised(y)
    res = SteadySolver(rate.op, rate.fp, rate.grids, rate.n).solve(
        u, tol=tol, picard_steps=0, max_newton=max_newton)
    calls = res.operator_calls
    if not res.converged:
        return None, calls, None
    y_star = np.concatenate(res.u)
    y_now = np.concatenate(u)
    _, J = rate.evaluate(y_star, True)
    r_now = rate.evaluate(y_now)[0]
    delta0 = y_now - y_star
    rho = r_now - J @ delta0
    lam = np.sort(-np.linalg.eigvals(J).real)
    gauge, rest = lam[:rate.S], lam[rate.S:]
    if rest.size == 0 or rest[0] <= 0.0 or np.abs(gauge).max() > 1e-6 * rest[0]:
        return None, calls, None
    err = float(np.sqrt(np.mean((rho / rest[0] / atol) ** 2)))
    if not (np.isfinite(err) and err < 0.5):
        return None, calls, err
    return LinearTail(float(t), y_star, J, delta0, float(rest[0]), err, res.newton_steps,
                      calls), calls, err
