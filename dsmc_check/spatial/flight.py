"""Flight of the periodic box: free motion with the exact Ornstein-Uhlenbeck bath, periodic wrap.

Stream function ``stream_periodic`` (interface: dsmc_check/spatial/engine.py).  Over a time ``h``
each Cartesian component follows the Langevin equation of docs/physics.md#heat-bath,
``dx = v dt``, ``dv = -beta v dt + sqrt(2 D) dW``, whose exact propagator is Gaussian
(Chandrasekhar, Rev. Mod. Phys. 15, 1 (1943), eqs. 171-176; Gillespie, Am. J. Phys. 64, 225 (1996)):

    v(h) = e v0 + xi_v,            e = exp(-beta h)
    x(h) = x0 + (1 - e)/beta v0 + xi_x
    Var xi_v = s (1 - e^2),  Cov(xi_x, xi_v) = s (1 - e)^2 / beta,
    Var xi_x = s (2 beta h - 3 + 4 e - e^2) / beta^2,     s = D/beta = T_b/m  (recipes 1, 2);

white noise (beta = 0): ``Var xi_v = 2 D h``, ``Cov = D h^2``, ``Var xi_x = 2 D h^3 / 3``;
no bath: free flight.  Two standard normals per component (xi_v = a z1, xi_x = c1 z1 + c2 z2).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .rng import JIT_OPTIONS, PARALLEL_OPTIONS, _xo_normal, block_state

__all__ = ["flight_coefficients", "stream_periodic", "BLOCK"]

#: particles per random stream in a flight (fixed: results independent of the thread count)
BLOCK = 4096


@njit(**JIT_OPTIONS)
def flight_coefficients(spp, h):
    """Per species (S, 5): ``e``, ``fv = int_0^h e^(-beta s) ds``, ``a``, ``c1``, ``c2`` of the
    exact propagator (module docstring), for flight time ``h``."""
    ns = spp.shape[0]
    out = np.zeros((ns, 5))
    for i in range(ns):
        beta = spp[i, 1]
        var = spp[i, 2]
        diff = spp[i, 3]
        if beta > 0.0:
            u = beta * h
            e = math.exp(-u)
            fv = -math.expm1(-u) / beta
            vv = var * (-math.expm1(-2.0 * u))
            cxv = var * fv * fv * beta            # s (1 - e)^2 / beta
            if u < 1e-2:                          # series of 2u - 3 + 4e - e^2 (cancellation)
                poly = u * u * u * (2.0 / 3.0 - u * (0.5 - u * (7.0 / 30.0 - u / 12.0)))
            else:
                poly = 2.0 * u - 3.0 + 4.0 * e - e * e
            vx = var * poly / (beta * beta)
        elif diff > 0.0:
            e = 1.0
            fv = h
            vv = 2.0 * diff * h
            cxv = diff * h * h
            vx = 2.0 * diff * h * h * h / 3.0
        else:
            out[i, 0] = 1.0
            out[i, 1] = h
            continue
        a = math.sqrt(vv)
        c1 = cxv / a if a > 0.0 else 0.0
        out[i, 0] = e
        out[i, 1] = fv
        out[i, 2] = a
        out[i, 3] = c1
        out[i, 4] = math.sqrt(max(0.0, vx - c1 * c1))
    return out


@njit(**PARALLEL_OPTIONS)
def stream_periodic(x, v, sp, h, t, box, spp, wp, key, acc):
    """Exact bath flight over ``h`` and periodic wrap into [0, box) on every axis (see module
    docstring); adds the bath's energy change per species to ``acc[:, 0]``."""
    n = x.shape[0]
    d = x.shape[1]
    ns = spp.shape[0]
    co = flight_coefficients(spp, h)
    nblk = (n + BLOCK - 1) // BLOCK
    part = np.zeros((nblk, ns))
    ki, wi, fi = _zig()
    for blk in prange(nblk):
        s0, s1, s2, s3 = block_state(key, blk)
        for p in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            i = sp[p]
            e = co[i, 0]
            fv = co[i, 1]
            a = co[i, 2]
            c1 = co[i, 3]
            c2 = co[i, 4]
            de = 0.0
            for c in range(d):
                v0 = v[p, c]
                if a > 0.0:
                    z1, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                    z2, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                    v1 = e * v0 + a * z1
                    xc = x[p, c] + fv * v0 + c1 * z1 + c2 * z2
                    v[p, c] = v1
                    de += v1 * v1 - v0 * v0
                else:
                    xc = x[p, c] + fv * v0
                L = box[c]
                if xc < 0.0 or xc >= L:
                    xc -= L * math.floor(xc / L)
                    if xc >= L or xc < 0.0:   # rounding at the edge
                        xc = 0.0
                x[p, c] = xc
            part[blk, i] += 0.5 * spp[i, 0] * de
    for blk in range(nblk):
        for i in range(ns):
            acc[i, 0] += part[blk, i]


@njit(**JIT_OPTIONS)
def _zig():
    """Ziggurat tables of dsmc_check.kernels (computed once per call; 3 x 257 numbers)."""
    return _ZIG_KI, _ZIG_WI, _ZIG_FI


def _tables():
    from ..kernels import ziggurat_tables
    return ziggurat_tables()


_ZIG_KI, _ZIG_WI, _ZIG_FI = _tables()
