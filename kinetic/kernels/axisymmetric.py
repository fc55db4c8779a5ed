"""Collision kernels on axisymmetric velocity grids in d = 3 (numba, pure functions).

Notation as in ``kernels.cartesian`` (docs/physics.md#collision-rule and
docs/physics.md#collision-integral): species i at post-collision velocity v, partner j at w,
g = v - w, impact vector s with s.g > 0, restituting velocities

    v'' = v - (1 + 1/alpha) mu_ji (g.s) s,     w'' = w + (1 + 1/alpha) mu_ij (g.s) s,

gain G_ij(v) = sigma^2 alpha^-2 int dw int ds Theta(s.g)(s.g) f_i(v'') f_j(w''), loss
nu_ij(v) f_i(v) with nu_ij(v) = sigma^2 int dw f_j(w) int ds Theta(s.g)(s.g).

The distinguished axis is z. f_i depends on (z, r), r = (v_x^2 + v_y^2)^(1/2), and is even in r.
Grid of one species: nodes (z0 + a hz, r0 + b hr), a = 0..n-1, b = 0..m-1, r0 = hr / 2 (cell
centres in r), values u[a, b] = ln f. Between nodes ln f is the tensor product of cubic Lagrange
interpolants (4 x 4 nodes); in r the stencil near the axis uses the mirror nodes r = -r_b with
u(-r_b) = u(r_b) (evenness), so the interpolant is smooth across the axis. Beyond the grid (both
ends in z, the outer end in r) the quadratic through the last three nodes of that axis. Any
ln f = c0 + c1 z + c2 z^2 + c3 r^2 (every drifting Maxwellian with T_par != T_perp) is reproduced
exactly everywhere, so the elastic Maxwellian is an exact fixed point of the discrete gain.
Outside the grid the extrapolated value is capped at ``ucap`` (``AxisymmetricGrid.cap``).

``gain_loss_pair`` is longer than 80 lines because gain and loss share one compiled loop over
the quadrature samples (the loss on exactly the samples of the gain).
"""
import math

import numpy as np
from numba import njit, prange

from . import JIT_OPTIONS, PARALLEL_OPTIONS

# value-safe fast-math flags, as the Cartesian gain kernel
FAST_OPTIONS = dict(PARALLEL_OPTIONS, fastmath={"contract", "reassoc", "arcp", "afn", "nsz"})


# _weights_z is the Cartesian kernels' _weights1, kept here on purpose: numba's cache of this
# module tracks this file only, so a helper inlined from another module could go stale here
# when that module changes.
@njit(inline="always", **JIT_OPTIONS)
def _weights_z(p, n):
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
def _mirror(k):
    return k if k >= 0 else -1 - k


@njit(inline="always", **JIT_OPTIONS)
def _weights_r(p, m):
    """Stencil in r at fractional position p = r / hr - 1/2 >= -1/2 (node b at p = b; the
    mirror node -1-b at p = -1-b holds the value of node b): returns
    (k0, k1, k2, k3, w0, w1, w2, w3, outside), value = sum w_q u[k_q]."""
    if p > m - 1.0:
        t = p - (m - 3.0)
        return (m - 4, m - 3, m - 2, m - 1, 0.0, 0.5 * (t - 1.0) * (t - 2.0), -t * (t - 2.0),
                0.5 * t * (t - 1.0), True)
    base = int(math.floor(p)) - 1
    if base > m - 4:
        base = m - 4
    t = p - base
    t1 = t - 1.0
    t2 = t - 2.0
    t3 = t - 3.0
    return (_mirror(base), _mirror(base + 1), _mirror(base + 2), _mirror(base + 3),
            -t1 * t2 * t3 / 6.0, t * t2 * t3 / 2.0, -t * t1 * t3 / 2.0, t * t1 * t2 / 6.0, False)


@njit(inline="always", **JIT_OPTIONS)
def _interp(u, z0, r0, ihz, ihr, ucap, z, r):
    """ln f of the interpolant at (z, r), r >= 0."""
    n = u.shape[0]
    m = u.shape[1]
    bz, a0, a1, a2, a3, oz = _weights_z((z - z0) * ihz, n)
    k0, k1, k2, k3, b0, b1, b2, b3, orr = _weights_r((r - r0) * ihr, m)
    r_0 = u[bz, k0] * b0 + u[bz, k1] * b1 + u[bz, k2] * b2 + u[bz, k3] * b3
    r_1 = u[bz + 1, k0] * b0 + u[bz + 1, k1] * b1 + u[bz + 1, k2] * b2 + u[bz + 1, k3] * b3
    r_2 = u[bz + 2, k0] * b0 + u[bz + 2, k1] * b1 + u[bz + 2, k2] * b2 + u[bz + 2, k3] * b3
    r_3 = u[bz + 3, k0] * b0 + u[bz + 3, k1] * b1 + u[bz + 3, k2] * b2 + u[bz + 3, k3] * b3
    val = a0 * r_0 + a1 * r_1 + a2 * r_2 + a3 * r_3
    if (oz or orr) and val > ucap:
        val = ucap
    return val


@njit(**JIT_OPTIONS)
def interp_log_axi(u, z0, r0, hz, hr, ucap, zs, rs, out):
    """ln f of the interpolant at the points (zs[p], rs[p]), rs >= 0."""
    for p in range(zs.shape[0]):
        out[p] = _interp(u, z0, r0, 1.0 / hz, 1.0 / hr, ucap, zs[p], abs(rs[p]))


@njit(inline="always", **JIT_OPTIONS)
def _edges(rv, width, rmax, npan, ed):
    """Edges of the radial partner panels of ``width`` up to ``rmax`` into ``ed``, with an
    extra edge at ``rv`` (the cone point of |g|) unless within 1e-9 width of an edge."""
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
def gain_loss_pair(ui, gi, capi, uj, gj, capj, czj, rmax, width, xg, wg, th_c, th_s, th_w,
                   ps_c, ps_s, ps_w, im_x, im_y, im_z, im_w, ki, kj, coef, sig, b1,
                   G, nu, mom):
    """Gain, loss frequency and parallel momentum-transfer density of the ordered pair (i, j)
    at every node (z_a, r_b) of species i (the node's velocity is v = (r_b, 0, z_a)).

    ``gi``, ``gj``: grid geometry (z0, r0, hz, hr); ``capi``, ``capj``: extrapolation caps.
    Partner in spherical coordinates around the partner's centre (0, 0, ``czj``): radius on
    Gauss-Legendre panels (``xg``, ``wg`` on [-1, 1]) of ``width`` up to ``rmax``, one panel
    broken at |v - c_j| (the cone point of |g|); polar angle theta to e = (v - c_j)/|v - c_j|
    from ``th_c, th_s, th_w`` (weights with sin theta, summing to 2); azimuth psi about e in
    the half range [0, pi) from ``ps_c, ps_s, ps_w`` (weights summing to 2 pi: the integrand is
    even in psi, the reflection y -> -y that leaves v and both axisymmetric f invariant).
    Impact vectors s = x ghat + y t1 + z t2 (``im_x`` = s.ghat > 0) with weights ``im_w``
    (factor s.ghat included, sum B_1). ``ki = (1+1/alpha) mu_ji``, ``kj = (1+1/alpha) mu_ij``,
    ``coef = sigma^2/alpha^2``, ``sig = sigma^2``, ``b1 = B_1``.

    Adds G[a, b] (gain), nu[a, b] (loss frequency, same samples), mom[a, b] = int dw f_j |g| g_z.
    """
    n = ui.shape[0]
    m = ui.shape[1]
    ihzi = 1.0 / gi[2]
    ihri = 1.0 / gi[3]
    ihzj = 1.0 / gj[2]
    ihrj = 1.0 / gj[3]
    nt = th_c.shape[0]
    npsi = ps_c.shape[0]
    ns = im_x.shape[0]
    ng = xg.shape[0]
    npan = int(math.ceil(rmax / width - 1e-9))
    for cell in prange(n * m):
        a = cell // m
        b = cell - a * m
        ed = np.empty(npan + 2)
        vz = gi[0] + a * gi[2]
        vx = gi[1] + b * gi[3]
        dz = vz - czj
        rv = math.sqrt(vx * vx + dz * dz)
        ex = vx / rv
        ez = dz / rv
        # e1 in the (x, z) plane perpendicular to e, e2 = y
        e1x = ez
        e1z = -ex
        ne = _edges(rv, width, rmax, npan, ed)
        accG = 0.0
        accN = 0.0
        accM = 0.0
        for p in range(ne - 1):
            lo = ed[p]
            hi = ed[p + 1]
            half = 0.5 * (hi - lo)
            for q in range(ng):
                rho = lo + half * (xg[q] + 1.0)
                wr = half * wg[q] * rho * rho
                for t in range(nt):
                    ct = th_c[t]
                    st = th_s[t]
                    wrt = wr * th_w[t]
                    for k in range(npsi):
                        c1 = st * ps_c[k]
                        c2 = st * ps_s[k]
                        wx = rho * (ct * ex + c1 * e1x)
                        wy = rho * c2
                        wz = czj + rho * (ct * ez + c1 * e1z)
                        gx = vx - wx
                        gy = -wy
                        gz = vz - wz
                        gn = math.sqrt(gx * gx + gy * gy + gz * gz)
                        if gn == 0.0:
                            continue
                        base = wrt * ps_w[k] * gn
                        fw = math.exp(_interp(uj, gj[0], gj[1], ihzj, ihrj, capj, wz,
                                              math.sqrt(wx * wx + wy * wy)))
                        accN += base * fw
                        accM += base * fw * gz
                        hx = gx / gn
                        hy = gy / gn
                        hz = gz / gn
                        # orthonormal t1, t2 perpendicular to ghat
                        if abs(hz) < 0.9:
                            # t1 = z x ghat / |.|
                            t1x = -hy
                            t1y = hx
                            t1z = 0.0
                        else:
                            # t1 = x x ghat / |.|
                            t1x = 0.0
                            t1y = -hz
                            t1z = hy
                        nrm = 1.0 / math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
                        t1x *= nrm
                        t1y *= nrm
                        t1z *= nrm
                        t2x = hy * t1z - hz * t1y
                        t2y = hz * t1x - hx * t1z
                        t2z = hx * t1y - hy * t1x
                        accs = 0.0
                        for s in range(ns):
                            sx = im_x[s] * hx + im_y[s] * t1x + im_z[s] * t2x
                            sy = im_x[s] * hy + im_y[s] * t1y + im_z[s] * t2y
                            sz = im_x[s] * hz + im_y[s] * t1z + im_z[s] * t2z
                            gs = gn * im_x[s]
                            kv = ki * gs
                            kw = kj * gs
                            px = vx - kv * sx
                            py = -kv * sy
                            qx = wx + kw * sx
                            qy = wy + kw * sy
                            li = _interp(ui, gi[0], gi[1], ihzi, ihri, capi, vz - kv * sz,
                                         math.sqrt(px * px + py * py))
                            lj = _interp(uj, gj[0], gj[1], ihzj, ihrj, capj, wz + kw * sz,
                                         math.sqrt(qx * qx + qy * qy))
                            accs += im_w[s] * math.exp(li + lj)
                        accG += base * accs
        G[a, b] += coef * accG
        nu[a, b] += sig * b1 * accN
        mom[a, b] += accM


@njit(**PARALLEL_OPTIONS)
def weak_moments_pair(zi, ri, Wfi, zj, rj, Wfj, cphi, sphi, kf, b3, a4, c4, out):
    """Collisional moments of psi = v_z, v_z^2, v_x^2 + v_y^2 from the weak form
    (docs/physics.md#collision-integral), v' = v - K (g.s) s, K = (1+alpha) mu_ji, with the
    impact integrals done analytically (d = 3): int ds Theta (s.g)^2 s = B_3 |g| g,
    int ds Theta (s.g)^3 s s = |g|^3 (A ghat ghat + C I). Nodes are rings: node a of species i
    at (r_a, 0, z_a), node b of j at (r_b cos phi, r_b sin phi, z_b), the ring average over phi
    by the midpoint rule (``cphi``, ``sphi``: cos, sin of the lattice). ``Wfi``: weights times
    values. Result without sigma^2: out[a, 0] momentum z, out[a, 1] psi = v_z^2,
    out[a, 2] psi = v_x^2 + v_y^2 per node a of species i (no reduction across threads)."""
    na = zi.shape[0]
    nb = zj.shape[0]
    nphi = cphi.shape[0]
    inv = 1.0 / nphi
    for a in prange(na):
        vz = zi[a]
        vx = ri[a]
        m0 = 0.0
        e0 = 0.0
        e1 = 0.0
        for b in range(nb):
            gz = vz - zj[b]
            wgt = Wfj[b] * inv
            for k in range(nphi):
                gx = vx - rj[b] * cphi[k]
                gy = -rj[b] * sphi[k]
                gp2 = gx * gx + gy * gy
                g2 = gp2 + gz * gz
                gn = math.sqrt(g2)
                pz = -kf * b3 * gn * gz
                m0 += wgt * pz
                e0 += wgt * (2.0 * pz * vz + kf * kf * gn * (a4 * gz * gz + c4 * g2))
                e1 += wgt * (2.0 * (-kf * b3 * gn * gx) * vx
                             + kf * kf * gn * (a4 * gp2 + 2.0 * c4 * g2))
        out[a, 0] = Wfi[a] * m0
        out[a, 1] = Wfi[a] * e0
        out[a, 2] = Wfi[a] * e1
