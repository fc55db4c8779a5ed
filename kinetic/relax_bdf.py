"""scipy's BDF with a Newton iteration that can stop after one correction (kinetic.relaxation).

scipy.integrate.BDF (variable order 1-5, quasi-constant step, L. F. Shampine and M. W. Reichelt,
SIAM J. Sci. Comput. 18, 1 (1997)) solves each step's implicit system by simplified Newton and
declares convergence only from the *rate* of two successive corrections, so every step costs at
least two evaluations of the right-hand side. On the relaxation's rates (a collision operator
evaluation is 0.04 s at the standard preset, its Jacobian about as much) nearly every step
converged in exactly those two, and the second correction was far below the tolerance.

:class:`RelaxBDF` keeps scipy's steps, orders, error estimates and dense output and changes the
convergence test only, as CVODE does (A. C. Hindmarsh et al., ACM Trans. Math. Softw. 31, 363
(2005); ``crate`` of cvNls): the convergence rate ``crate`` of the last iterations is carried
from step to step (reset to 1 with every new Jacobian), and a correction ``dy`` is accepted when
``min(1, crate) |dy| < newton_tol``, |.| the error norm of the step, so a step whose first
correction is already small enough costs one evaluation. The Newton tolerance is scipy's for
its default rtol, 0.03 of the error tolerance (with the relaxation's rtol = 1e-12, scipy's
formula max(10 eps / rtol, min(0.03, sqrt(rtol))) would give 2.2e-3, 14 times stricter than
the error test needs). A divergent iteration (rate >= 1) or four iterations without convergence
still re-evaluate the Jacobian and then halve the step, as in scipy.

Second change: the rate's ``jac`` may return the right-hand side at the same point with the
Jacobian (``jac_with_rhs``); the first Newton evaluation after a new Jacobian, taken at the same
predicted state, then reuses it.

Third change (optional, ``lu_scale``): the iteration matrix I - c J is factorised as
W^-1 (I - c J) W, W = diag(lu_scale(y)) at the current state, and each correction solved as
W (W^-1 (I - c J) W)^-1 W^-1 b: the same correction in exact arithmetic. With unknowns of very
different sizes (f itself at nodes where f ~ 1e-25 next to ln f ~ 1 elsewhere, kinetic.relax_vars)
and a dense row and column (the cooling frame's ln lambda), partial pivoting on the unscaled matrix
leaves rounding errors of eps times the large unknowns in the small ones, far above their
tolerance; scaled by f at those nodes, the matrix is the well-conditioned one of ln f.

The code of ``_step_impl`` follows scipy 1.17 (scipy/integrate/_ivp/bdf.py, BSD licence) line by
line except for the Newton iteration. ``_step_impl`` is longer than 80 lines because it is
scipy's step as scipy writes it, so that the two can be compared line by line.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import BDF
from scipy.integrate._ivp.bdf import MAX_FACTOR, MAX_ORDER, MIN_FACTOR, NEWTON_MAXITER, change_D
from scipy.integrate._ivp.common import norm

__all__ = ["RelaxBDF"]

#: Newton tolerance in units of the error tolerance (scipy's value for its default rtol)
NEWTON_TOL = 0.03


class RelaxBDF(BDF):
    """scipy.integrate.BDF with the carried convergence rate (module docstring).

    ``jac_with_rhs``: optional callable(t, y) -> (rhs, Jacobian); used in place of ``jac`` when
    given, and its rhs serves the first Newton iteration at that point."""

    def __init__(self, fun, t0, y0, t_bound, jac_with_rhs=None, **kw):
        self._pair = jac_with_rhs
        self._cached = None
        jac = kw.pop("jac", None)
        if jac_with_rhs is not None:
            def jac(t, y):
                r, J = jac_with_rhs(t, y)
                self._cached = None if r is None else (np.array(y, copy=True),
                                                       np.asarray(r, float))
                return J
        lu_scale = kw.pop("lu_scale", None)
        super().__init__(fun, t0, y0, t_bound, jac=jac, **kw)
        self.newton_tol = NEWTON_TOL
        self.crate = 1.0
        self.newton_iterations = 0
        if lu_scale is not None:
            self._scale_lu(lu_scale)

    def _scale_lu(self, lu_scale):
        """Newton's linear systems solved in the variables x / w, w = lu_scale(y) at the
        factorisation (module docstring, third change): the same solution in exact arithmetic."""
        lu, solve_lu = self.lu, self.solve_lu

        def lu_scaled(A):
            w = np.asarray(lu_scale(self.y), float)
            return lu(A * (w[None, :] / w[:, None])), w

        def solve_scaled(LU, b):
            return LU[1] * solve_lu(LU[0], b / LU[1])

        self.lu, self.solve_lu = lu_scaled, solve_scaled

    def _rhs(self, t, y):
        if self._cached is not None:
            y0, r = self._cached
            self._cached = None
            if y0.shape == y.shape and np.array_equal(y0, y):
                return r
        return self.fun(t, y)

    def _newton(self, t_new, y_predict, c, psi, LU, scale):
        """(converged, iterations, y, d): the BDF system by simplified Newton with the
        carried rate ``self.crate``."""
        d = 0
        y = y_predict.copy()
        dy_norm_old = None
        for k in range(NEWTON_MAXITER):
            f = self._rhs(t_new, y)
            self.newton_iterations += 1
            if not np.all(np.isfinite(f)):
                return False, k + 1, y, d
            dy = self.solve_lu(LU, c * f - psi - d)
            dy_norm = norm(dy / scale)
            if dy_norm_old is not None:
                rate = dy_norm / dy_norm_old
                if rate >= 1 or rate ** (NEWTON_MAXITER - k) / (1 - rate) * dy_norm > self.newton_tol:
                    self.crate = max(self.crate, min(rate, 1.0))
                    return False, k + 1, y, d
                self.crate = max(0.3 * self.crate, rate)
            y += dy
            d += dy
            if dy_norm == 0 or min(1.0, self.crate) * dy_norm < self.newton_tol:
                return True, k + 1, y, d
            dy_norm_old = dy_norm
        return False, NEWTON_MAXITER, y, d

    def _step_impl(self):
        t = self.t
        D = self.D

        max_step = self.max_step
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        if self.h_abs > max_step:
            h_abs = max_step
            change_D(D, self.order, max_step / self.h_abs)
            self.n_equal_steps = 0
        elif self.h_abs < min_step:
            h_abs = min_step
            change_D(D, self.order, min_step / self.h_abs)
            self.n_equal_steps = 0
        else:
            h_abs = self.h_abs

        atol, rtol, order = self.atol, self.rtol, self.order
        alpha, gamma, error_const = self.alpha, self.gamma, self.error_const

        J = self.J
        LU = self.LU
        current_jac = self.jac is None

        step_accepted = False
        while not step_accepted:
            if h_abs < min_step:
                return False, self.TOO_SMALL_STEP

            h = h_abs * self.direction
            t_new = t + h

            if self.direction * (t_new - self.t_bound) > 0:
                t_new = self.t_bound
                change_D(D, order, np.abs(t_new - t) / h_abs)
                self.n_equal_steps = 0
                LU = None

            h = t_new - t
            h_abs = np.abs(h)

            y_predict = np.sum(D[:order + 1], axis=0)

            scale = atol + rtol * np.abs(y_predict)
            psi = np.dot(D[1: order + 1].T, gamma[1: order + 1]) / alpha[order]

            converged = False
            c = h / alpha[order]
            while not converged:
                if LU is None:
                    LU = self.lu(self.I - c * J)

                converged, n_iter, y_new, d = self._newton(t_new, y_predict, c, psi, LU, scale)

                if not converged:
                    if current_jac:
                        break
                    J = self.jac(t_new, y_predict)
                    self.crate = 1.0
                    LU = None
                    current_jac = True

            if not converged:
                factor = 0.5
                h_abs *= factor
                change_D(D, order, factor)
                self.n_equal_steps = 0
                LU = None
                continue

            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)

            scale = atol + rtol * np.abs(y_new)
            error = error_const[order] * d
            error_norm = norm(error / scale)

            if error_norm > 1:
                factor = max(MIN_FACTOR, safety * error_norm ** (-1 / (order + 1)))
                h_abs *= factor
                change_D(D, order, factor)
                self.n_equal_steps = 0
            else:
                step_accepted = True

        self.n_equal_steps += 1

        self.t = t_new
        self.y = y_new

        self.h_abs = h_abs
        self.J = J
        self.LU = LU

        D[order + 2] = d - D[order + 1]
        D[order + 1] = d
        for i in reversed(range(order + 1)):
            D[i] += D[i + 1]

        if self.n_equal_steps < order + 1:
            return True, None

        if order > 1:
            error_m = error_const[order - 1] * D[order]
            error_m_norm = norm(error_m / scale)
        else:
            error_m_norm = np.inf

        if order < MAX_ORDER:
            error_p = error_const[order + 1] * D[order + 2]
            error_p_norm = norm(error_p / scale)
        else:
            error_p_norm = np.inf

        error_norms = np.array([error_m_norm, error_norm, error_p_norm])
        with np.errstate(divide='ignore'):
            factors = error_norms ** (-1 / np.arange(order, order + 3))

        delta_order = np.argmax(factors) - 1
        order += delta_order
        self.order = order

        factor = min(MAX_FACTOR, safety * np.max(factors))
        self.h_abs *= factor
        change_D(D, order, factor)
        self.n_equal_steps = 0
        self.LU = None

        return True, None
