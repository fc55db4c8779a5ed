"""Collision step of the spatial DSMC: positions frozen, each cell evolves for a time dt.

**hard_sphere** (:func:`collide_hard_sphere`): the Kac master equation of the particles of a cell,
pair (a, b) colliding at rate ``k_ij |g_ab|`` with ``k_ij = sigma_ij^(d-1) B_1 w / V_c``
(w the real particles per simulated one, docs/physics.md#collision-integral; ``V_c`` the area
(volume) of cell c that the particles can reach at the step's time: the full cell, or for a cell
crossed by the harmonic wall its part above the wall, cells.accessible_volumes), solved exactly
over dt by uniformisation:
candidates arrive at the majorant rate ``n(n-1)/2 k_max G`` (exponential gaps), the pair is drawn
uniformly and accepted with probability ``k_ij |g| / (k_max G)``.  ``G = r_1 + r_2`` with r_1 >= r_2
the two largest ``|v_a - u|`` in the cell (u the cell's mean velocity), a strict bound of every
``|g_ab| <= |v_a - u| + |v_b - u|``; after an accepted collision G becomes the sum of the two largest
of {r_1, r_2, |v_a' - u|, |v_b' - u|}, which stays a strict bound (u is conserved by collisions),
and the rate is raised from that instant on.  So there is no exceedance and no time-step bias in
the selection: within the cell the step is exact; the only error of the scheme is the splitting
with the flight (engine.py).  Cells are processed in ``nchunk`` fixed chunks in parallel, chunk k
with its own random stream ``block_state(key, k)``.

**fixed_rate** (:func:`collide_fixed_rate`): the paper's rule (Sec. III B, after Baldassarri et
al.): each particle in turn (cell order) initiates a collision with probability ``p = dt/tau_c``
and picks its partner among the other particles within ``r_B`` (minimum image on periodic axes)
with probability proportional to ``|g|``; serial (partners cross chunk borders).  Its rate is
``1/tau_c`` per particle whatever the local density, so it has no cell volume: a cell crossed by
the moving wall needs no correction (the disk of radius r_B may reach below the wall, where no
particle is, which only thins the candidates).

Both apply the corrected collision rule (docs/physics.md#collision-rule): with ``q = (g.s) s`` (s drawn with weight
``Theta(s.g)(s.g)``, dsmc_check.kernels.impact_vector),
``v_a' = v_a - (1 + alpha) mu_ba q``, ``v_b' = v_b + (1 + alpha) mu_ab q``.

``collide_hard_sphere`` and ``collide_fixed_rate`` are longer than 80 lines because each is one
compiled per-cell loop (selection, acceptance, the collision and the bookkeeping) whose state
stays in registers; split into calls, numba would pass arrays with reference counting on every
candidate.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..kernels import apply_rule, impact_vector
from .rng import JIT_INLINE, JIT_OPTIONS, PARALLEL_OPTIONS, _xo_below, _xo_next, _xo_uniform, \
    block_state

__all__ = ["pair_collide", "collide_hard_sphere", "collide_fixed_rate"]


@njit(**JIT_INLINE)
def pair_collide(v, a, b, q, alpha, mu_ab):
    """Corrected rule for particles a, b of ``v`` (N, d); ``mu_ab = m_a/(m_a+m_b)``
    (:func:`dsmc_check.kernels.apply_rule`). Returns ``(|v_a|^2, |v_a'|^2, |v_b|^2, |v_b'|^2)``."""
    return apply_rule(v, a, b, q, (1.0 + alpha) * (1.0 - mu_ab), (1.0 + alpha) * mu_ab,
                      v.shape[1])


@njit(**JIT_INLINE)
def _top2(r1, r2, x):
    if x > r1:
        return x, r1
    if x > r2:
        return r1, x
    return r1, r2


@njit(**JIT_INLINE)
def _dist_u(v, p, u):
    s = 0.0
    for c in range(v.shape[1]):
        w = v[p, c] - u[c]
        s += w * w
    return math.sqrt(s)


@njit(**PARALLEL_OPTIONS)
def collide_hard_sphere(v, sp, start, kmat, vcell, alpha, masses, dt, key, nchunk,
                        e_coll, w4_coll, n_coll, n_cand, pid, last, no_repeat, vol=None):
    """Hard-sphere collisions in every cell over ``dt`` (module docstring).

    ``pid`` (N,) particle ids, ``last`` (N,) id of each particle's last partner (-1: none),
    updated here.  ``no_repeat`` = 1: a candidate pair that are each other's last partners
    (an immediate repeat, impossible for receding hard disks) is replaced by a new partner for
    the first member drawn among the other particles of the cell (Bird's no-repeat rule, which
    keeps the number of candidates; in cells of 2 the candidate is dropped).

    ``kmat`` (S, S) = ``sigma_ij^(d-1) B_1 w``, divided here by the cell volume: ``vcell`` for
    every cell, or ``vol[c]`` (ncell,) when given (the accessible volume of each cell);
    accumulators per chunk: ``e_coll`` (nchunk, S) energy change, ``w4_coll`` (nchunk, S) change
    of sum |v|^4, ``n_coll`` (nchunk, S, S) accepted collisions per species pair (i <= j),
    ``n_cand`` (nchunk,) candidates."""
    d = v.shape[1]
    ncell = start.shape[0] - 1
    kmax = 0.0
    for i in range(kmat.shape[0]):
        for j in range(kmat.shape[1]):
            kmax = max(kmax, kmat[i, j])
    per = (ncell + nchunk - 1) // nchunk
    for ch in prange(nchunk):
        s0, s1, s2, s3 = block_state(key, ch)
        u = np.empty(d)
        g = np.empty(d)
        q = np.empty(d)
        for cell in range(ch * per, min(ncell, (ch + 1) * per)):
            p0 = start[cell]
            n = start[cell + 1] - p0
            if n < 2:
                continue
            for c in range(d):
                u[c] = 0.0
            for p in range(p0, p0 + n):
                for c in range(d):
                    u[c] += v[p, c]
            for c in range(d):
                u[c] /= n
            r1 = 0.0
            r2 = 0.0
            for p in range(p0, p0 + n):
                r1, r2 = _top2(r1, r2, _dist_u(v, p, u))
            bound = r1 + r2
            if bound <= 0.0:
                continue
            if vol is None:
                kc = kmax / vcell
            else:
                kc = kmax / vol[cell]
            npair = 0.5 * n * (n - 1)
            rate = npair * kc * bound
            tt = 0.0
            while True:
                uu, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
                tt -= math.log(1.0 - uu) / rate
                if tt >= dt:
                    break
                r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
                a, s0, s1, s2, s3 = _xo_below(r >> np.uint64(32), n, s0, s1, s2, s3)
                b, s0, s1, s2, s3 = _xo_below(r & np.uint64(0xFFFFFFFF), n - 1, s0, s1, s2, s3)
                b += np.int64(b >= a)
                if no_repeat != 0 and last[p0 + a] == pid[p0 + b] and \
                        last[p0 + b] == pid[p0 + a]:
                    if n < 3:
                        continue
                    bad = b
                    while b == bad or b == a:
                        r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
                        b, s0, s1, s2, s3 = _xo_below(r >> np.uint64(32), n, s0, s1, s2, s3)
                a += p0
                b += p0
                n_cand[ch] += 1
                i = sp[a]
                j = sp[b]
                g2 = 0.0
                for c in range(d):
                    gc = v[a, c] - v[b, c]
                    g[c] = gc
                    g2 += gc * gc
                gn = math.sqrt(g2)
                uu, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
                if uu * kmax * bound >= kmat[i, j] * gn:
                    continue
                u1, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
                u2 = 0.0
                if d == 3:
                    u2, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
                impact_vector(g, gn, u1, u2, q)
                mi = masses[i]
                mj = masses[j]
                a0, a1, b0, b1 = pair_collide(v, a, b, q, alpha[i, j], mi / (mi + mj))
                e_coll[ch, i] += 0.5 * mi * (a1 - a0)
                e_coll[ch, j] += 0.5 * mj * (b1 - b0)
                w4_coll[ch, i] += a1 * a1 - a0 * a0
                w4_coll[ch, j] += b1 * b1 - b0 * b0
                n_coll[ch, min(i, j), max(i, j)] += 1
                last[a] = pid[b]
                last[b] = pid[a]
                r1, r2 = _top2(r1, r2, _dist_u(v, a, u))
                r1, r2 = _top2(r1, r2, _dist_u(v, b, u))
                if r1 + r2 > bound:
                    bound = r1 + r2
                    rate = npair * kc * bound


@njit(**JIT_OPTIONS)
def collide_fixed_rate(x, v, sp, start, nc, box, periodic, reach, radius, prob, alpha, masses,
                       key, e_coll, w4_coll, n_coll, n_init, n_lonely, buf_i, buf_w):
    """The paper's fixed-rate rule over one step (module docstring).

    ``nc`` (d,) cells per axis, ``periodic`` (d,) int64 (1: minimum image on that axis),
    ``reach`` (d,) cells searched on each side (``ceil(radius / cell length)``; the driver
    ensures ``2 reach + 1 <= nc`` on periodic axes), ``prob = dt / tau_c``.  Accumulators as
    in :func:`collide_hard_sphere` (one chunk: index 0); ``n_init`` (S,) initiations,
    ``n_lonely`` (1,) initiators with no particle within ``radius``.  ``buf_i`` (N,) int64,
    ``buf_w`` (N,) float64 work arrays."""
    d = v.shape[1]
    ncell = start.shape[0] - 1
    r2max = radius * radius
    s0, s1, s2, s3 = block_state(key, 0)
    g = np.empty(d)
    q = np.empty(d)
    ci = np.empty(d, dtype=np.int64)
    nnb = 1
    for k in range(d):
        nnb *= 2 * reach[k] + 1
    for cell in range(ncell):
        rem = cell
        for k in range(d):
            ci[k] = rem % nc[k]
            rem //= nc[k]
        for a in range(start[cell], start[cell + 1]):
            uu, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            if uu >= prob:
                continue
            i = sp[a]
            n_init[i] += 1
            m = 0
            tot = 0.0
            for nb in range(nnb):
                rem = nb
                flat = 0
                mul = 1
                ok = True
                for k in range(d):
                    off = rem % (2 * reach[k] + 1) - reach[k]
                    rem //= 2 * reach[k] + 1
                    ck = ci[k] + off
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
                    if r2 >= r2max:
                        continue
                    g2 = 0.0
                    for c in range(d):
                        gc = v[a, c] - v[b, c]
                        g2 += gc * gc
                    tot += math.sqrt(g2)
                    buf_i[m] = b
                    buf_w[m] = tot
                    m += 1
            if m == 0 or tot <= 0.0:
                n_lonely[0] += 1
                continue
            uu, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            target = uu * tot
            lo = 0
            hi = m - 1
            while lo < hi:                      # first index with cumulative weight > target
                mid = (lo + hi) // 2
                if buf_w[mid] > target:
                    hi = mid
                else:
                    lo = mid + 1
            b = buf_i[lo]
            j = sp[b]
            g2 = 0.0
            for c in range(d):
                gc = v[a, c] - v[b, c]
                g[c] = gc
                g2 += gc * gc
            gn = math.sqrt(g2)
            u1, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            u2 = 0.0
            if d == 3:
                u2, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            impact_vector(g, gn, u1, u2, q)
            mi = masses[i]
            mj = masses[j]
            a0, a1, b0, b1 = pair_collide(v, a, b, q, alpha[i, j], mi / (mi + mj))
            e_coll[0, i] += 0.5 * mi * (a1 - a0)
            e_coll[0, j] += 0.5 * mj * (b1 - b0)
            w4_coll[0, i] += a1 * a1 - a0 * a0
            w4_coll[0, j] += b1 * b1 - b0 * b0
            n_coll[0, min(i, j), max(i, j)] += 1
