"""Collision kernels on two-dimensional Cartesian velocity grids (numba, pure functions).

Notation (docs/physics.md#collision-rule and docs/physics.md#collision-integral, docs of the radial kernels in ``kernels.collision``): species
i at post-collision velocity v, partner j at w, g = v - w, impact vector s with s.g > 0,
restituting velocities

    v'' = v - (1 + 1/alpha) mu_ji (g.s) s,     w'' = w + (1 + 1/alpha) mu_ij (g.s) s,

gain G_ij(v) = sigma^(d-1) alpha^-2 int dw int ds Theta(s.g)(s.g) f_i(v'') f_j(w''), loss
nu_ij(v) f_i(v) with nu_ij(v) = sigma^(d-1) int dw f_j(w) int ds Theta(s.g)(s.g).

Grid of one species: nodes (x0 + a hx, y0 + b hy), a, b = 0..n-1, values u[a, b] = ln f. Between
nodes ln f is the tensor product of cubic Lagrange interpolants (4 x 4 nodes); beyond the grid
along an axis the quadratic through the last three nodes of that axis (so any quadratic ln f,
i.e. any drifting anisotropic Maxwellian, is reproduced exactly everywhere: the elastic
Maxwellian is an exact fixed point of the discrete gain). Outside the grid the extrapolated
value is at most ``LOCAL_MARGIN`` above the interpolant at the nearest point of the grid (the
corner node beyond a corner, the cubic along the edge beyond an edge; a Maxwellian centred on
the grid falls off from there, so it stays exact) and at most the scalar ``ucap``
(``CartesianGrid.cap``, or the relaxation's low cap). The scalar cap alone let the tail beyond
a corner rise ~22 e-folds above the corner (docs/numerics.md, issue 16).

``gain_loss_pair`` is longer than 80 lines because gain and loss share one compiled loop over
the quadrature samples (the loss on exactly the samples of the gain), whose state stays in
registers.
"""
import math

import numpy as np
from numba import njit, prange

from . import JIT_OPTIONS, PARALLEL_OPTIONS

# The gain kernel with the value-safe fast-math flags (contraction to FMA, reassociation, fast
# reciprocals and functions; no assumption of finite values): 1.56x faster, results equal to
# 6e-16 relative (measured at N = 16 on one core).
FAST_OPTIONS = dict(PARALLEL_OPTIONS, fastmath={"contract", "reassoc", "arcp", "afn", "nsz"})

LOCAL_MARGIN = 1.0   # e-folds of the extrapolation above its nearest grid point (docstring)


@njit(inline="always", **JIT_OPTIONS)
def _weights1(p, n):
    """1-D stencil at fractional node position p (node k at p = k): returns
    (base, w0, w1, w2, w3, outside) with value = sum_k w_k u[base + k]."""
    if p < 0.0:
        t = p
        return 0, 0.5 * (t - 1.0) * (t - 2.0), -t * (t - 2.0), 0.5 * t * (t - 1.0), 0.0, True
    if p > n - 1.0:
        t = p - (n - 3.0)
        return n - 4, 0.0, 0.5 * (t - 1.0) * (t - 2.0), -t * (t - 2.0), 0.5 * t * (t - 1.0), True
    base = int(math.floor(p)) - 1
    if base < 0:
        base = 0
    if base > n - 4:
        base = n - 4
    t = p - base
    t1 = t - 1.0
    t2 = t - 2.0
    t3 = t - 3.0
    return (base, -t1 * t2 * t3 / 6.0, t * t2 * t3 / 2.0, -t * t1 * t3 / 2.0, t * t1 * t2 / 6.0,
            False)


@njit(inline="always", **JIT_OPTIONS)
def _interp2(u, x0, y0, ihx, ihy, ucap, x, y):
    """ln f of the interpolant at (x, y)."""
    n = u.shape[0]
    m = u.shape[1]
    bx, a0, a1, a2, a3, ox = _weights1((x - x0) * ihx, n)
    by, b0, b1, b2, b3, oy = _weights1((y - y0) * ihy, m)
    r0 = u[bx, by] * b0 + u[bx, by + 1] * b1 + u[bx, by + 2] * b2 + u[bx, by + 3] * b3
    r1 = u[bx + 1, by] * b0 + u[bx + 1, by + 1] * b1 + u[bx + 1, by + 2] * b2 + u[bx + 1, by + 3] * b3
    r2 = u[bx + 2, by] * b0 + u[bx + 2, by + 1] * b1 + u[bx + 2, by + 2] * b2 + u[bx + 2, by + 3] * b3
    r3 = u[bx + 3, by] * b0 + u[bx + 3, by + 1] * b1 + u[bx + 3, by + 2] * b2 + u[bx + 3, by + 3] * b3
    val = a0 * r0 + a1 * r1 + a2 * r2 + a3 * r3
    if ox or oy:
        lim = _bound(u, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy, ucap)
        if val > lim:
            val = lim
    return val


@njit(inline="always", **JIT_OPTIONS)
def _boundary_value(u, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy):
    """ln f at the grid point nearest to a point outside the grid (``_weights1`` stencils;
    ``ox``/``oy``: beyond x/y): a corner node's value, or the cubic along the edge."""
    ix = bx if bx == 0 else bx + 3
    iy = by if by == 0 else by + 3
    if ox and oy:
        return u[ix, iy]
    if ox:
        return u[ix, by] * b0 + u[ix, by + 1] * b1 + u[ix, by + 2] * b2 + u[ix, by + 3] * b3
    return u[bx, iy] * a0 + u[bx + 1, iy] * a1 + u[bx + 2, iy] * a2 + u[bx + 3, iy] * a3


@njit(inline="always", **JIT_OPTIONS)
def _bound(u, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy, ucap):
    """Bound of the extrapolation: ``LOCAL_MARGIN`` above ``_boundary_value``, at most ucap."""
    lim = _boundary_value(u, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy) + LOCAL_MARGIN
    return lim if lim < ucap else ucap


@njit(**JIT_OPTIONS)
def interp_log2(u, x0, y0, hx, hy, ucap, xs, ys, out):
    """ln f of the interpolant at the points (xs[p], ys[p])."""
    for p in range(xs.shape[0]):
        out[p] = _interp2(u, x0, y0, 1.0 / hx, 1.0 / hy, ucap, xs[p], ys[p])


@njit(inline="always", **JIT_OPTIONS)
def panel_edges(rv, width, rmax, npan, ed):
    """Edges of the radial partner panels of ``width`` up to ``rmax`` into ``ed`` (length
    >= npan + 2), with an extra edge at the node's distance ``rv`` from the partner's drift (the
    integrand's cone point) unless it falls within 1e-9 width of an edge; returns their number."""
    ed[0] = 0.0
    ne = 1
    for k in range(1, npan + 1):
        e = min(k * width, rmax)
        prev = ed[ne - 1]
        if prev < rv < e and rv - prev > 1e-9 * width and e - rv > 1e-9 * width:
            ed[ne] = rv
            ne += 1
        ed[ne] = e
        ne += 1
    return ne


@njit(**FAST_OPTIONS)
def gain_loss_pair(ui, gi, capi, uj, gj, capj, cj, rmax, width, xg, wg, th_c, th_s, th_w,
                   im_c, im_s, im_w, ki, kj, coef, sig, b1, G, nu, mom):
    """Gain, loss frequency and momentum-transfer density of the ordered pair (i, j) at every
    node of species i.

    ``gi``, ``gj``: grid geometry (x0, y0, hx, hy); ``capi``, ``capj``: extrapolation caps.
    Partner quadrature in polar coordinates around the partner's centre ``cj``: radius on
    Gauss-Legendre panels (nodes ``xg``, weights ``wg`` on [-1, 1]) of ``width`` up to ``rmax``,
    one panel broken at rho = |v - cj| (the cone point of |g|); direction angle relative to
    v - cj from the lattice ``th_c, th_s`` (cos, sin) with weights ``th_w`` (summing to 2 pi);
    impact angle phi to g-hat from ``im_c, im_s`` with weights ``im_w`` (the factor cos phi
    included, summing to B_1). ``ki = (1+1/alpha) mu_ji``, ``kj = (1+1/alpha) mu_ij``,
    ``coef = sigma/alpha^2``, ``sig = sigma``, ``b1 = B_1``.

    Adds G[a, b] (gain), nu[a, b] (loss frequency, on the same samples), and
    mom[a, b, :] = int dw f_j(w) |g| g (the partner average of the momentum transfer).
    """
    n = ui.shape[0]
    m = ui.shape[1]
    npan = int(math.ceil(rmax / width - 1e-9))
    for a in prange(n):
        ed = np.empty(npan + 2)
        for b in range(m):
            accG, accN, accMx, accMy = _node_gain_loss(
                gi[0] + a * gi[2], gi[1] + b * gi[3], ui, gi, capi, uj, gj, capj, cj, rmax,
                width, xg, wg, th_c, th_s, th_w, im_c, im_s, im_w, ki, kj, ed, npan)
            G[a, b] += coef * accG
            nu[a, b] += sig * b1 * accN
            mom[a, b, 0] += accMx
            mom[a, b, 1] += accMy


@njit(inline="always", **JIT_OPTIONS)
def _node_gain_loss(vx, vy, ui, gi, capi, uj, gj, capj, cj, rmax, width, xg, wg, th_c, th_s,
                    th_w, im_c, im_s, im_w, ki, kj, ed, npan):
    """The sums of ``gain_loss_pair`` at one node v = (vx, vy) of species i: (gain sum, loss
    sum, momentum sums x, y) before the prefactors (the same samples and order)."""
    ihxi = 1.0 / gi[2]
    ihyi = 1.0 / gi[3]
    ihxj = 1.0 / gj[2]
    ihyj = 1.0 / gj[3]
    nt = th_c.shape[0]
    ns = im_c.shape[0]
    ng = xg.shape[0]
    dx = vx - cj[0]
    dy = vy - cj[1]
    rv = math.sqrt(dx * dx + dy * dy)
    ex = dx / rv if rv > 0.0 else 1.0
    ey = dy / rv if rv > 0.0 else 0.0
    ne = panel_edges(rv, width, rmax, npan, ed)
    accG = 0.0
    accN = 0.0
    accMx = 0.0
    accMy = 0.0
    for p in range(ne - 1):
        half = 0.5 * (ed[p + 1] - ed[p])
        for q in range(ng):
            rho = ed[p] + half * (xg[q] + 1.0)
            wr = half * wg[q] * rho
            for t in range(nt):
                wx = cj[0] + rho * (ex * th_c[t] - ey * th_s[t])
                wy = cj[1] + rho * (ey * th_c[t] + ex * th_s[t])
                gx = vx - wx
                gy = vy - wy
                gn = math.sqrt(gx * gx + gy * gy)
                if gn == 0.0:
                    continue
                base = wr * th_w[t] * gn
                fw = math.exp(_interp2(uj, gj[0], gj[1], ihxj, ihyj, capj, wx, wy))
                accN += base * fw
                accMx += base * fw * gx
                accMy += base * fw * gy
                hx = gx / gn
                hy = gy / gn
                accs = 0.0
                for s in range(ns):
                    sx = im_c[s] * hx - im_s[s] * hy
                    sy = im_s[s] * hx + im_c[s] * hy
                    gs = gn * im_c[s]
                    kv = ki * gs
                    kw = kj * gs
                    li = _interp2(ui, gi[0], gi[1], ihxi, ihyi, capi, vx - kv * sx, vy - kv * sy)
                    lj = _interp2(uj, gj[0], gj[1], ihxj, ihyj, capj, wx + kw * sx, wy + kw * sy)
                    accs += im_w[s] * math.exp(li + lj)
                accG += base * accs
    return accG, accN, accMx, accMy


@njit(**FAST_OPTIONS)
def gain_loss_nodes(nodes, ui, gi, capi, uj, gj, capj, cj, rmax, width, xg, wg, th_c, th_s,
                    th_w, im_c, im_s, im_w, ki, kj, coef, sig, b1, G, nu, mom):
    """``gain_loss_pair`` at the listed nodes of species i only (``nodes``: (K, 2) integer
    array of (a, b)); the same quadrature, arguments and outputs (the other nodes untouched).
    Used for the accurate quadrature on part of a grid (``operators.cartesian_disc``)."""
    npan = int(math.ceil(rmax / width - 1e-9))
    for k in prange(nodes.shape[0]):
        ed = np.empty(npan + 2)
        a = nodes[k, 0]
        b = nodes[k, 1]
        sG, sN, sx, sy = _node_gain_loss(gi[0] + a * gi[2], gi[1] + b * gi[3], ui, gi, capi,
                                         uj, gj, capj, cj, rmax, width, xg, wg, th_c, th_s,
                                         th_w, im_c, im_s, im_w, ki, kj, ed, npan)
        G[a, b] += coef * sG
        nu[a, b] += sig * b1 * sN
        mom[a, b, 0] += sx
        mom[a, b, 1] += sy


@njit(**PARALLEL_OPTIONS)
def weak_moments_pair(xi, yi, Wfi, xj, yj, Wfj, kf, b3, a4, c4, out):
    """Collisional moments of psi = v_x, v_y, v_x^2, v_y^2 from the weak form (docs/physics.md#collision-integral):

        int psi J_ij dv1 = sigma^(d-1) int int f_i(v) f_j(w) int ds Theta(s.g)(s.g) [psi(v') - psi(v)],
        v' = v - K (g.s) s,  K = (1+alpha) mu_ji,

    with the impact integrals done analytically (2-D): int ds Theta (s.g)^2 s = B_3 |g| g and
    int ds Theta (s.g)^3 s s = |g|^3 (A g-hat g-hat + C I). Point sets (xi, yi) with weights
    times values ``Wfi`` (all nodes of species i), the same for j; a double sum over all node
    pairs (midpoint rule, independent of the gain quadrature). Result without the factor
    sigma^(d-1): out[a, 0:2] momentum, out[a, 2:4] second moments, per node a of species i
    (summed by the caller; no reduction across threads).
    """
    na = xi.shape[0]
    nb = xj.shape[0]
    for a in prange(na):
        vx = xi[a]
        vy = yi[a]
        m0 = 0.0
        m1 = 0.0
        e0 = 0.0
        e1 = 0.0
        for b in range(nb):
            gx = vx - xj[b]
            gy = vy - yj[b]
            g2 = gx * gx + gy * gy
            gn = math.sqrt(g2)
            wgt = Wfj[b]
            # momentum: -K B3 |g| g
            px = -kf * b3 * gn * gx
            py = -kf * b3 * gn * gy
            m0 += wgt * px
            m1 += wgt * py
            # psi = v_k^2: -2 K B3 |g| g_k v_k + K^2 |g|^3 (A ghat_k^2 + C)
            e0 += wgt * (2.0 * px * vx + kf * kf * gn * (a4 * gx * gx + c4 * g2))
            e1 += wgt * (2.0 * py * vy + kf * kf * gn * (a4 * gy * gy + c4 * g2))
        out[a, 0] = Wfi[a] * m0
        out[a, 1] = Wfi[a] * m1
        out[a, 2] = Wfi[a] * e0
        out[a, 3] = Wfi[a] * e1


@njit(inline="always", **JIT_OPTIONS)
def _boundary_add(J, row, m, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy, scale):
    """J[row, node] += scale * d(``_boundary_value``) / d u[node]."""
    ix = bx if bx == 0 else bx + 3
    iy = by if by == 0 else by + 3
    if ox and oy:
        J[row, ix * m + iy] += scale
    elif ox:
        bw = (b0, b1, b2, b3)
        for q in range(4):
            J[row, ix * m + by + q] += scale * bw[q]
    else:
        aw = (a0, a1, a2, a3)
        for k in range(4):
            J[row, (bx + k) * m + iy] += scale * aw[k]


@njit(inline="always", **JIT_OPTIONS)
def _stencil_add(J, row, u, x0, y0, ihx, ihy, ucap, x, y, scale):
    """J[row, node] += scale * d(interpolant at (x, y)) / d u[node] over the 4 x 4 stencil
    (nodes flattened row-major); where the extrapolated value is bounded, the derivative of the
    bound (the boundary value's under the local bound, nothing under the scalar cap)."""
    n = u.shape[0]
    m = u.shape[1]
    bx, a0, a1, a2, a3, ox = _weights1((x - x0) * ihx, n)
    by, b0, b1, b2, b3, oy = _weights1((y - y0) * ihy, m)
    if ox or oy:
        lim = _bound(u, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy, ucap)
        if _interp2(u, x0, y0, ihx, ihy, ucap, x, y) >= lim:
            if lim < ucap:       # the local bound: the derivative of the boundary value
                _boundary_add(J, row, m, bx, by, a0, a1, a2, a3, b0, b1, b2, b3, ox, oy,
                              scale)
            return
    aw = (a0, a1, a2, a3)
    bw = (b0, b1, b2, b3)
    for k in range(4):
        ak = scale * aw[k]
        base = (bx + k) * m + by
        for q in range(4):
            J[row, base + q] += ak * bw[q]


@njit(**PARALLEL_OPTIONS)
def gain_loss_jacobian_pair(ui, gi, capi, uj, gj, capj, cj, rmax, width, xg, wg, th_c, th_s,
                            th_w, im_c, im_s, im_w, ki, kj, coef, sig, b1, JGi, JGj, JNj):
    """Derivatives of the raw gain G_ij and loss frequency nu_ij of ``gain_loss_pair`` (same
    arguments and samples) with respect to the nodal ln f (flattened row-major):
    JGi[r, c] += dG[r] / du_i[c], JGj[r, c] += dG[r] / du_j[c], JNj[r, c] += dnu[r] / du_j[c],
    r = a * m + b the node of species i. Each sample's exp(l_i + l_j) times the interpolation
    weights of its two 4 x 4 stencils (the preconditioner's coarse Jacobian,
    docs/numerics.md#steady-solver).

    Longer than 80 lines because it walks exactly the sample loop of ``gain_loss_pair``.
    """
    n = ui.shape[0]
    m = ui.shape[1]
    ihxi = 1.0 / gi[2]
    ihyi = 1.0 / gi[3]
    ihxj = 1.0 / gj[2]
    ihyj = 1.0 / gj[3]
    nt = th_c.shape[0]
    ns = im_c.shape[0]
    ng = xg.shape[0]
    npan = int(math.ceil(rmax / width - 1e-9))
    for a in prange(n):
        ed = np.empty(npan + 2)
        for b in range(m):
            row = a * m + b
            vx = gi[0] + a * gi[2]
            vy = gi[1] + b * gi[3]
            dx = vx - cj[0]
            dy = vy - cj[1]
            rv = math.sqrt(dx * dx + dy * dy)
            if rv > 0.0:
                ex = dx / rv
                ey = dy / rv
            else:
                ex = 1.0
                ey = 0.0
            ne = panel_edges(rv, width, rmax, npan, ed)
            for p in range(ne - 1):
                lo = ed[p]
                hi = ed[p + 1]
                half = 0.5 * (hi - lo)
                for q in range(ng):
                    rho = lo + half * (xg[q] + 1.0)
                    wr = half * wg[q] * rho
                    for t in range(nt):
                        cx = ex * th_c[t] - ey * th_s[t]
                        cy = ey * th_c[t] + ex * th_s[t]
                        wx = cj[0] + rho * cx
                        wy = cj[1] + rho * cy
                        gx = vx - wx
                        gy = vy - wy
                        gn = math.sqrt(gx * gx + gy * gy)
                        if gn == 0.0:
                            continue
                        base = wr * th_w[t] * gn
                        fw = math.exp(_interp2(uj, gj[0], gj[1], ihxj, ihyj, capj, wx, wy))
                        _stencil_add(JNj, row, uj, gj[0], gj[1], ihxj, ihyj, capj, wx, wy,
                                     sig * b1 * base * fw)
                        hx = gx / gn
                        hy = gy / gn
                        for s in range(ns):
                            sx = im_c[s] * hx - im_s[s] * hy
                            sy = im_s[s] * hx + im_c[s] * hy
                            gs = gn * im_c[s]
                            kv = ki * gs
                            kw = kj * gs
                            xi_ = vx - kv * sx
                            yi_ = vy - kv * sy
                            xj_ = wx + kw * sx
                            yj_ = wy + kw * sy
                            li = _interp2(ui, gi[0], gi[1], ihxi, ihyi, capi, xi_, yi_)
                            lj = _interp2(uj, gj[0], gj[1], ihxj, ihyj, capj, xj_, yj_)
                            e = coef * base * im_w[s] * math.exp(li + lj)
                            _stencil_add(JGi, row, ui, gi[0], gi[1], ihxi, ihyi, capi, xi_,
                                         yi_, e)
                            _stencil_add(JGj, row, uj, gj[0], gj[1], ihxj, ihyj, capj, xj_,
                                         yj_, e)
