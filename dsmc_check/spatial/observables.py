"""Sampling kernels of the spatial DSMC: velocity moments and pdfs, density grids, pair counts.

* :func:`sample_velocities`: per species ``<|v|^2>, <|v|^4>, <|v|^6>`` (bath frame) and the
  histograms of the reduced speed and of every component scaled by the snapshot's own T_i (the
  same bins and definitions as dsmc_check.kernels.sample_moments; docs/physics.md#observables).
* :func:`density_counts`: particles per species in the bins of a uniform grid.
* :func:`pair_counts`: for the given centre particles, the number of particles of each species
  within each radius ``r_edges[k]`` (minimum image on periodic axes), by the cell lists of the
  engine (particles sorted by cell, ``start``), searching ``reach`` cells on each side; this is
  the numerator of the paper's cumulative correlation
  ``C_ab(r) = (1/(N(N-1))) sum_{i != j} Theta(r - |x_i^a - x_j^b|)`` (Sec. III B).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .rng import JIT_OPTIONS, PARALLEL_OPTIONS

__all__ = ["sample_velocities", "density_counts", "pair_counts"]


@njit(**JIT_OPTIONS)
def sample_velocities(v, sp, ns, cmax, n_speed, wmax, n_comp, moments, speed_counts,
                      comp_counts):
    """Moments ``moments[i] = (<v^2>, <v^4>, <v^6>)`` and histogram counts (added) of one
    snapshot; ``c = |v| / sqrt(2 T_i/m_i)`` on ``n_speed`` bins of [0, cmax), components
    ``v_k / sqrt(T_i/m_i)`` on ``n_comp`` bins of [-wmax, wmax), ``T_i = m_i <v^2>/d``."""
    n, d = v.shape
    s2 = np.zeros(ns)
    s4 = np.zeros(ns)
    s6 = np.zeros(ns)
    cnt = np.zeros(ns)
    for p in range(n):
        v2 = 0.0
        for c in range(d):
            v2 += v[p, c] * v[p, c]
        i = sp[p]
        s2[i] += v2
        s4[i] += v2 * v2
        s6[i] += v2 * v2 * v2
        cnt[i] += 1.0
    cs = np.zeros(ns)
    ws = np.zeros(ns)
    for i in range(ns):
        m2 = s2[i] / max(cnt[i], 1.0)
        moments[i, 0] = m2
        moments[i, 1] = s4[i] / max(cnt[i], 1.0)
        moments[i, 2] = s6[i] / max(cnt[i], 1.0)
        if m2 > 0.0:
            cs[i] = math.sqrt(0.5 * d / m2) * n_speed / cmax
            ws[i] = math.sqrt(d / m2)
    wscale = n_comp / (2.0 * wmax)
    for p in range(n):
        i = sp[p]
        if cs[i] <= 0.0:
            continue
        v2 = 0.0
        for c in range(d):
            vc = v[p, c]
            v2 += vc * vc
            xx = (vc * ws[i] + wmax) * wscale
            if xx >= 0.0 and xx < n_comp:
                comp_counts[i, int(xx)] += 1
        xx = math.sqrt(v2) * cs[i]
        if xx < n_speed:
            speed_counts[i, int(xx)] += 1


@njit(**JIT_OPTIONS)
def density_counts(x, sp, box, ng, counts):
    """Add the particles of each species to ``counts`` (S, ng_0 * ng_1 [* ng_2]) on the uniform
    grid with ``ng`` (d,) bins per axis (flat index ``i_0 + ng_0 (i_1 + ng_1 i_2)``)."""
    n, d = x.shape
    for p in range(n):
        idx = 0
        mul = 1
        for k in range(d):
            ik = int(x[p, k] * ng[k] / box[k])
            if ik >= ng[k]:
                ik = ng[k] - 1
            idx += mul * ik
            mul *= ng[k]
        counts[sp[p], idx] += 1


@njit(**PARALLEL_OPTIONS)
def pair_counts(x, sp, start, nc, box, periodic, reach, centres, r_edges, ns, out):
    """``out[c, j, k]`` += number of particles of species j (other than the centre) within
    ``r_edges[k]`` of centre particle ``centres[c]`` (module docstring).  ``reach`` (d,) cells
    searched on each side; where ``2 reach + 1 >= nc`` the whole axis is searched once."""
    d = x.shape[1]
    nr = r_edges.shape[0]
    rmax2 = r_edges[nr - 1] * r_edges[nr - 1]
    span = np.empty(d, dtype=np.int64)
    whole = np.zeros(d, dtype=np.int64)
    nnb = 1
    for k in range(d):
        if 2 * reach[k] + 1 >= nc[k]:
            span[k] = nc[k]
            whole[k] = 1
        else:
            span[k] = 2 * reach[k] + 1
        nnb *= span[k]
    r2e = r_edges * r_edges
    for c in prange(centres.shape[0]):
        a = centres[c]
        ci = np.empty(d, dtype=np.int64)
        for k in range(d):
            ik = int(x[a, k] * nc[k] / box[k])
            ci[k] = min(ik, nc[k] - 1)
        hist = np.zeros((ns, nr), dtype=np.int64)
        for nb in range(nnb):
            rem = nb
            flat = 0
            mul = 1
            ok = True
            for k in range(d):
                off = rem % span[k]
                rem //= span[k]
                if whole[k] == 1:
                    ck = off
                else:
                    ck = ci[k] + off - reach[k]
                    if ck < 0 or ck >= nc[k]:
                        if periodic[k] == 0:
                            ok = False
                            break
                        ck = ck % nc[k]
                flat += mul * ck
                mul *= nc[k]
            if not ok:
                continue
            for b in range(start[flat], start[flat + 1]):
                if b == a:
                    continue
                r2 = 0.0
                for k in range(d):
                    dx = x[b, k] - x[a, k]
                    if periodic[k] != 0:
                        dx -= box[k] * round(dx / box[k])
                    r2 += dx * dx
                if r2 >= rmax2:
                    continue
                # first edge with r2 < r_edge^2 (binary search), then cumulative below
                lo_ = 0
                hi_ = nr - 1
                while lo_ < hi_:
                    mid = (lo_ + hi_) // 2
                    if r2e[mid] > r2:
                        hi_ = mid
                    else:
                        lo_ = mid + 1
                hist[sp[b], lo_] += 1
        for j in range(ns):
            acc = 0
            for k in range(nr):
                acc += hist[j, k]
                out[c, j, k] += acc
