"""Mixed unknowns of the relaxation integrator: ln f at some nodes, f itself at the others.

The relaxation's state is y = ln f (kinetic.relax_rate.KineticRate; f > 0 by construction). A
node whose f is being *filled* by collisions, the tail of a cold species next to a hot one,
follows f_a(t) = f_a(0) + g_a t + O(t^2) (g_a its gain), which is smooth on the collision time,
while ln f_a(t) = ln(f_a(0) + g_a t) bends on the node's own time f_a(0) / g_a: from 1e-20 in the
floor of the start's tail to ~1 at the bulk. In ln f an error-controlled integrator resolves
every one of these bends (measured on paper_default from T = (3, 0.2): 270 BDF steps to
t = 0.1); in f they are straight lines. A node whose f *drains* by many decades (the tail of a
cooling species, f ~ exp(-m v^2 / 2T(t))) is the opposite case: smooth in ln f, stiff in f.

So each node gets its own unknown,

    z_a = exp(y_a)   (a in F, the filling nodes: d ln f_a/dt > 0 at the segment's start),
    z_a = y_a        (the other nodes),

    dz_a/dt = z_a r_a(y)  (a in F),   r_a(y)  (else),     r = dy/dt of KineticRate,

with the exact Jacobian dz'/dz = diag(s) (dr/dy) diag(1/s) + diag(r on F), s_a = z_a on F and
1 elsewhere (chain rule of the componentwise map). The error is controlled relative to f on F
(atol_a = tol_a |z_a|, tol_a the tolerance of ln f at that node), which is the same measure as
the absolute error of ln f. A non-positive f on F makes the rate non-finite, which the BDF
treats as a failed Newton iteration (a smaller step); the driver rejects any step that would
accept one. Mass stays exact: the rate and every output use the normalised f
(kinetic.relax_rate.KineticRate.normalised).
"""
from __future__ import annotations

import numpy as np

__all__ = ["MixedRate", "filling_nodes"]


def filling_nodes(rate, y, r=None):
    """Mask of the nodes that are filled (d ln f/dt > 0) at the state ``y``; never the frame's
    ell of the cooling frame."""
    if r is None:
        r = rate(0.0, y)
    F = np.asarray(r > 0.0)
    if rate.comoving:
        F[-1] = False
    return F


class MixedRate:
    """The rate of z (module docstring) for a KineticRate ``rate`` and a node mask ``F``."""

    def __init__(self, rate, F):
        self.rate = rate
        self.F = np.asarray(F, bool)
        self.any = bool(self.F.any())

    def to_z(self, y):
        z = np.array(y, float)
        z[self.F] = np.exp(z[self.F])
        return z

    def to_y(self, z):
        y = np.array(z, float)
        if self.any:
            zf = y[self.F]
            with np.errstate(divide="ignore", invalid="ignore"):
                y[self.F] = np.where(zf > 0.0, np.log(np.where(zf > 0.0, zf, 1.0)), np.nan)
        return y

    def positive(self, z):
        return not self.any or bool(np.all(z[self.F] > 0.0))

    def __call__(self, t, z):
        y = self.to_y(z)
        if not np.all(np.isfinite(y)):
            return np.full(z.size, np.nan)
        r = self.rate.evaluate(y)[0]
        r[self.F] *= z[self.F]
        return r

    def jac(self, t, z):
        return self.jac_with_rhs(t, z)[1]

    def jac_with_rhs(self, t, z):
        """(dz/dt or None, Jacobian) at z: one evaluation for both (kinetic.relax_bdf)."""
        # scipy asks for the Jacobian at its predictor, which may put f <= 0 on F after a
        # failed step: the matrix of Newton's iteration is then taken at |f| (only the
        # iteration's convergence depends on it, not the solution; no rate is returned)
        bad = self.F & (z <= 0.0)
        z = np.where(bad, np.maximum(np.abs(z), 1e-300), z)
        y = self.to_y(z)
        r, M = self.rate.evaluate(y, True)
        if not self.any:
            return r, M
        s = np.where(self.F, z, 1.0)
        J = M * (s[:, None] / s[None, :])
        J[self.F, self.F] += r[self.F]
        r = r.copy()
        r[self.F] *= z[self.F]
        return (None if bad.any() else r), J

    def lu_scale(self, z):
        """Scale of the unknowns for Newton's linear systems (kinetic.relax_bdf): |z_a| on F,
        1 elsewhere, which makes W^-1 (I - c J) W the matrix of ln f."""
        return np.where(self.F, np.maximum(np.abs(z), 1e-300), 1.0)

    def atol(self, tol, z, dz=None):
        """Absolute tolerances of z from those of ln f: tol_a |z_a| on F, with |z_a| the larger
        of the state and its first-order prediction ``z + dz`` (the filling of a node within
        the step it starts from the floor)."""
        out = np.array(tol, float)
        if self.any:
            zf = np.abs(z[self.F])
            if dz is not None:
                zf = np.maximum(zf, np.abs(z[self.F] + dz[self.F]))
            out[self.F] = tol[self.F] * zf
        return out
