"""Collision-integral kernels on radial grids (numba).

Notation (docs/physics.md#collision-rule and docs/physics.md#collision-integral): species i at post-collision velocity v, partner j at w,
relative velocity g = v - w, unit impact vector s with s.g > 0. The restituting (pre-collision)
velocities are

    v'' = v - (1 + 1/alpha) mu_ji (g.s) s,     w'' = w + (1 + 1/alpha) mu_ij (g.s) s,

and the gain term of J_ij at v is

    G_ij(v) = sigma_ij^(d-1) alpha^-2 int dw int ds Theta(s.g) (s.g) f_i(|v''|) f_j(|w''|).

The distribution of each species is held as u = log f at the nodes of a uniform radial grid with
nodes at v_a = (a + 1/2) h; between nodes log f is interpolated by cubic Lagrange polynomials,
mirrored at v = 0 (f is even in v) and extrapolated beyond the last node by the quadratic through
the last three nodes (exact for a Maxwellian tail), or linearly when that quadratic would not
decay. Because log f of a Maxwellian is quadratic in v, the interpolant reproduces Maxwellians
exactly, which makes the elastic equilibrium an exact fixed point of the discrete gain.

All speeds are in the scene's reduced units; the kernels know nothing about the physics beyond
the collision rule.
"""
import math

import numpy as np
from numba import njit, prange

from . import JIT_OPTIONS, PARALLEL_OPTIONS
from .stencil import interp_log, interp_log_derivative, stencil, stencil_matrix  # noqa: F401


#: below this exponent math.exp returns exactly 0.0 (the smallest subnormal is exp(-744.44));
#: such gain samples are skipped, with their Jacobian scatter (samples beyond the far tail,
#: 20-28 % of them at alpha = 0.05)
EXP_ZERO = -745.2


@njit(**JIT_OPTIONS)
def pad_log(u):
    """Nodal log f padded for the kernels: two mirrored ghost nodes at v < 0, one dummy at the end.

    ``up[k + 2] = u[k]``, ``up[1] = u[0]``, ``up[0] = u[1]``; returns (up, mode) where ``mode``
    selects the extrapolation beyond the last node: 0 quadratic, 1 linear, 2 constant minus tau.
    """
    n = u.shape[0]
    up = np.zeros(n + 3)
    up[2:n + 2] = u
    up[1] = u[0]
    up[0] = u[1]
    last = n - 1
    s = 0.5 * (3.0 * u[last] - 4.0 * u[last - 1] + u[last - 2])
    q = u[last] - 2.0 * u[last - 1] + u[last - 2]
    if q <= 0.0 and s <= 0.0:
        mode = 0
    elif u[last] - u[last - 1] < 0.0:
        mode = 1
    else:
        mode = 2
    return up, mode


@njit(inline="always", **JIT_OPTIONS)
def _interp(up, n, mode, x):
    """Same interpolant as ``stencil`` on a padded array: returns (log f, b, w0, w1, w2, w3)
    with log f = sum_k w_k up[b + k] (+ offset folded into log f)."""
    last = n - 1
    if x > last:
        tau = x - last
        b = n - 1
        if mode == 0:
            w0 = 0.5 * (tau * tau + tau)
            w1 = -(tau * tau + 2.0 * tau)
            w2 = 0.5 * (tau * tau + 3.0 * tau + 2.0)
            return w0 * up[b] + w1 * up[b + 1] + w2 * up[b + 2], b, w0, w1, w2, 0.0
        if mode == 1:
            return -tau * up[b + 1] + (1.0 + tau) * up[b + 2], b, 0.0, -tau, 1.0 + tau, 0.0
        return up[b + 2] - tau, b, 0.0, 0.0, 1.0, 0.0
    fl = int(math.floor(x))
    base = fl - 1
    if base > n - 4:
        base = n - 4
    t = x - base
    t1 = t - 1.0
    t2 = t - 2.0
    t3 = t - 3.0
    w0 = -t1 * t2 * t3 / 6.0
    w1 = t * t2 * t3 / 2.0
    w2 = -t * t1 * t3 / 2.0
    w3 = t * t1 * t2 / 6.0
    b = base + 2
    return w0 * up[b] + w1 * up[b + 1] + w2 * up[b + 2] + w3 * up[b + 3], b, w0, w1, w2, w3


@njit(inline="always", **JIT_OPTIONS)
def _scatter4(dp, a, b, val, w0, w1, w2, w3):
    """Add ``val`` times the four stencil weights into row ``a`` of a padded Jacobian at
    columns b .. b + 3."""
    dp[a, b] += val * w0
    dp[a, b + 1] += val * w1
    dp[a, b + 2] += val * w2
    dp[a, b + 3] += val * w3


@njit(**JIT_OPTIONS)
def fold_ghosts(dGp, out):
    """Add a Jacobian with respect to padded nodes into one with respect to the real nodes."""
    n = out.shape[1]
    for a in range(out.shape[0]):
        out[a, 0] += dGp[a, 1]
        out[a, 1] += dGp[a, 0]
        for k in range(n):
            out[a, k] += dGp[a, k + 2]


@njit(inline="always", **JIT_OPTIONS)
def _relative(v, w, cos_t, sin_t):
    """Partner velocity w (cos_t, sin_t) against v along x: returns (wx, wy, |g|, ghat_x, ghat_y)
    for g = v - w (ghat = 0 when g = 0)."""
    wx = w * cos_t
    wy = w * sin_t
    gx = v - wx
    gy = -wy
    gn = math.sqrt(gx * gx + gy * gy)
    if gn == 0.0:
        return wx, wy, 0.0, 0.0, 0.0
    return wx, wy, gn, gx / gn, gy / gn


@njit(inline="always", **JIT_OPTIONS)
def _restituting_positions(v, w, wx, wy, gn, ghx, ghy, sxs, sys, ki, kj, inv_hi, inv_hj):
    """Fractional node positions x = |v''| / h_i - 1/2 and |w''| / h_j - 1/2 of the restituting
    speeds for one impact vector s = sxs ghat + sys ghat_perp (module docstring)."""
    Sx = sxs * ghx - sys * ghy
    Sy = sxs * ghy + sys * ghx
    gs = gn * sxs
    K = ki * gs
    Kp = kj * gs
    vpp2 = v * v - 2.0 * K * v * Sx + K * K
    wpp2 = w * w + 2.0 * Kp * (wx * Sx + wy * Sy) + Kp * Kp
    if vpp2 < 0.0:
        vpp2 = 0.0
    if wpp2 < 0.0:
        wpp2 = 0.0
    return math.sqrt(vpp2) * inv_hi - 0.5, math.sqrt(wpp2) * inv_hj - 0.5


@njit(inline="always", **JIT_OPTIONS)
def _sample(upi, ni, modei, xi, upj, nj, modej, xj, weight, want_jac, dpi, dpj, a):
    """One gain sample, weight f_i(|v''|) f_j(|w''|) from the padded log-f interpolants, and
    its Jacobian scattered into row ``a`` of ``dpi``, ``dpj`` when ``want_jac``."""
    li, bi, a0, a1, a2, a3 = _interp(upi, ni, modei, xi)
    lj, bj, b0, b1, b2, b3 = _interp(upj, nj, modej, xj)
    if li + lj < EXP_ZERO:
        return 0.0      # exp underflows to exactly 0: the sample adds nothing (bit-identical)
    val = weight * math.exp(li + lj)
    if want_jac:
        _scatter4(dpi, a, bi, val, a0, a1, a2, a3)
        _scatter4(dpj, a, bj, val, b0, b1, b2, b3)
    return val


@njit(**PARALLEL_OPTIONS)
def gain_pair(ui, hi, uj, hj, va, wq, Wq, cth, sth, Wth, sx, sy, sz, Ws,
              ki, kj, coef, want_jac, G, dGi, dGj):
    """Gain term G_ij at the nodes ``va`` of species i, and optionally its Jacobian.

    Quadrature: partner speeds ``wq[a, :]`` with weights ``Wq[a, :]`` (measure omega_d w^(d-1) dw
    included; one rule per node, broken at w = v_a where the integrand has its cone point),
    relative direction of w against v given by ``cth, sth`` with weights ``Wth`` (sum 1), impact
    vector s = sx ghat + sy e1 + sz e2 with weights ``Ws`` that include the factor (s.ghat) and
    sum to B_1. ``ki = (1+1/alpha) mu_ji``, ``kj = (1+1/alpha) mu_ij``,
    ``coef = sigma_ij^(d-1) / alpha^2``.

    Adds into ``G`` (N_i,), and when ``want_jac`` into ``dGi[a, k] = dG[a]/du_i[k]`` and
    ``dGj[a, k] = dG[a]/du_j[k]``.
    """
    ni = va.shape[0]
    nj = uj.shape[0]
    nq = wq.shape[1]
    nt = cth.shape[0]
    ns = sx.shape[0]
    upi, modei = pad_log(ui)
    upj, modej = pad_log(uj)
    inv_hi = 1.0 / hi
    inv_hj = 1.0 / hj
    if want_jac:
        dpi = np.zeros((ni, ni + 3))
        dpj = np.zeros((ni, nj + 3))
    else:
        dpi = np.zeros((1, 1))
        dpj = np.zeros((1, 1))
    for a in prange(ni):
        v = va[a]
        acc_a = 0.0
        for q in range(nq):
            w = wq[a, q]
            for t in range(nt):
                wx, wy, gn, ghx, ghy = _relative(v, w, cth[t], sth[t])
                if gn == 0.0:
                    continue
                base = coef * Wq[a, q] * Wth[t] * gn
                for s in range(ns):
                    xi, xj = _restituting_positions(v, w, wx, wy, gn, ghx, ghy, sx[s], sy[s],
                                                    ki, kj, inv_hi, inv_hj)
                    acc_a += _sample(upi, ni, modei, xi, upj, nj, modej, xj, base * Ws[s],
                                     want_jac, dpi, dpj, a)
        G[a] += acc_a
    if want_jac:
        fold_ghosts(dpi, dGi)
        fold_ghosts(dpj, dGj)


@njit(**PARALLEL_OPTIONS)
def gain_geometry(hi, hj, va, wq, Wq, cth, sth, Wth, sx, sy, Ws, ki, kj, coef, B, X):
    """The part of ``gain_pair``'s samples that does not depend on u, for ``gain_pair_cached``.

    Same arguments as ``gain_pair`` (without u). Fills ``B[a, q, t] = coef Wq[a, q] Wth[t] |g|``
    (0 where g = 0: those samples are skipped) and ``X[a, q, t, s, 0]``, ``X[a, q, t, s, 1]``,
    the fractional node positions x = |v''| / h - 1/2 of the restituting speeds of species i
    and j (16 bytes per sample). The interpolation weights follow from x at evaluation, so the
    extrapolation beyond the last node (whose form depends on u) is the one ``gain_pair`` takes,
    and every floating-point operation is the same as there: the results agree bit for bit.
    """
    ni = va.shape[0]
    nq = wq.shape[1]
    nt = cth.shape[0]
    ns = sx.shape[0]
    inv_hi = 1.0 / hi
    inv_hj = 1.0 / hj
    for a in prange(ni):
        v = va[a]
        for q in range(nq):
            w = wq[a, q]
            for t in range(nt):
                wx, wy, gn, ghx, ghy = _relative(v, w, cth[t], sth[t])
                if gn == 0.0:
                    B[a, q, t] = 0.0
                    for s in range(ns):
                        X[a, q, t, s, 0] = 0.0
                        X[a, q, t, s, 1] = 0.0
                    continue
                B[a, q, t] = coef * Wq[a, q] * Wth[t] * gn
                for s in range(ns):
                    X[a, q, t, s, 0], X[a, q, t, s, 1] = _restituting_positions(
                        v, w, wx, wy, gn, ghx, ghy, sx[s], sy[s], ki, kj, inv_hi, inv_hj)


@njit(**PARALLEL_OPTIONS)
def gain_pair_cached(ui, uj, B, X, Ws, want_jac, G, dGi, dGj):
    """``gain_pair`` from the geometry ``B, X`` of ``gain_geometry`` (same grids and quadrature):
    the same G and Jacobian to the last bit, without recomputing the restituting speeds."""
    ni = B.shape[0]
    nj = uj.shape[0]
    nq = B.shape[1]
    nt = B.shape[2]
    ns = Ws.shape[0]
    upi, modei = pad_log(ui)
    upj, modej = pad_log(uj)
    if want_jac:
        dpi = np.zeros((ni, ni + 3))
        dpj = np.zeros((ni, nj + 3))
    else:
        dpi = np.zeros((1, 1))
        dpj = np.zeros((1, 1))
    for a in prange(ni):
        acc_a = 0.0
        for q in range(nq):
            for t in range(nt):
                base = B[a, q, t]
                if base == 0.0:
                    continue
                for s in range(ns):
                    acc_a += _sample(upi, ni, modei, X[a, q, t, s, 0], upj, nj, modej,
                                     X[a, q, t, s, 1], base * Ws[s], want_jac, dpi, dpj, a)
        G[a] += acc_a
    if want_jac:
        fold_ghosts(dpi, dGi)
        fold_ghosts(dpj, dGj)


@njit(**JIT_OPTIONS)
def weak_moments_pair(vp, Wv, Fi, wq, Wq, Fj, cth, sth, Wth, sx, sy, sz, Ws, kf, coef, out):
    """Collisional moments of psi = |v|^2 and |v|^4 from the weak form (docs/physics.md#collision-integral).

        int psi(v1) J_ij dv1 = sigma^(d-1) int int f_i(v1) f_j(v2) int ds Theta(s.g)(s.g)
                               [psi(v1') - psi(v1)],   v1' = v1 - (1+alpha) mu_ji (g.s) s.

    ``vp, Wv, Fi``: speeds, weights (with measure) and values of f_i; ``wq, Wq, Fj`` the same for
    the partner, one row per v-point (rules broken at w = v); ``kf = (1+alpha) mu_ji``;
    ``coef = sigma^(d-1)``. Adds into ``out[0]`` (psi = v^2) and ``out[1]`` (psi = v^4), and the
    gross turnovers (|psi(v1') - psi(v1)| in place of the difference) into ``out[2]``, ``out[3]``.
    Independent of the gain quadrature: only forward collisions.
    """
    nv = vp.shape[0]
    nq = wq.shape[1]
    nt = cth.shape[0]
    ns = sx.shape[0]
    m2 = 0.0
    m4 = 0.0
    g2 = 0.0
    g4 = 0.0
    for a in range(nv):
        v = vp[a]
        for q in range(nq):
            w = wq[a, q]
            pref = coef * Wv[a] * Fi[a] * Wq[a, q] * Fj[a, q]
            if pref == 0.0:
                continue
            for t in range(nt):
                wx, wy, gn, ghx, ghy = _relative(v, w, cth[t], sth[t])
                if gn == 0.0:
                    continue
                base = pref * Wth[t] * gn
                for s in range(ns):
                    Sx = sx[s] * ghx - sy[s] * ghy
                    K = kf * gn * sx[s]
                    vp2 = v * v - 2.0 * K * v * Sx + K * K
                    d2 = vp2 - v * v
                    d4 = vp2 * vp2 - v * v * v * v
                    m2 += base * Ws[s] * d2
                    m4 += base * Ws[s] * d4
                    g2 += base * Ws[s] * abs(d2)
                    g4 += base * Ws[s] * abs(d4)
    out[0] += m2
    out[1] += m4
    out[2] += g2
    out[3] += g4
