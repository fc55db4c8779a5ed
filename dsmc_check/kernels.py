"""Numba kernels of the homogeneous DSMC (all ``@njit``, one set of JIT options).

Physics: ``shared/PHYSICS.md`` section 2 (corrected binary collision rule), section 4 (exact
Ornstein-Uhlenbeck bath update), section 5 (observables).  Units are the scene's reduced units
(``T_b``, reference mass and diameter; velocities in sqrt(T_b / reference mass)).

State layout (flat float64 arrays, particles of species ``i`` stored contiguously in
``offsets[i]:offsets[i+1]``):

* ``vel``   (N, d)  velocities in the bath frame,
* ``tlast`` (N,)    time of each particle's last update.

A particle is only advanced to the current time when it is drawn as a collision candidate or
when the whole system is sampled; the bath is integrated exactly over the elapsed interval
(no time step, no splitting error).

Random numbers are explicit arguments (pre-drawn numpy arrays, consumed through position
counters held in ``pos``), so a run is reproducible bit for bit.  All kernels and their
callees live in this module (numba's cache does not track callees in other modules).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The one set of JIT options of the package (DESIGN.md: cache, numpy error model, no fastmath).
JIT_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)

# status codes of :func:`event_loop`
REACHED_END = 0
RANDOMS_EXHAUSTED = 1

# per-candidate upper bounds on random-number consumption
U_PER_CANDIDATE = 6      # pair type, index a, index b, acceptance, impact (2 in 3-D)


@njit(**JIT_OPTIONS)
def ou_advance(vel, tlast, a, t, beta, var, diff, mass, z, pos):
    """Advance particle ``a`` from ``tlast[a]`` to ``t`` with the exact bath propagator.

    Friction bath (recipes 1, 2; PHYSICS.md 4), per Cartesian component:
    ``v <- v e^(-beta dt) + sqrt(var (1 - e^(-2 beta dt))) xi``, ``var = D/beta = T_b/m``.
    White noise (``beta = 0``, ``diff = D > 0``): ``v <- v + sqrt(2 D dt) xi``.
    No bath: free flight (velocity unchanged).  ``xi`` are standard normals taken from ``z``
    at ``pos[1]``.  Returns the kinetic-energy change ``m/2 (|v'|^2 - |v|^2)`` (energy units).
    """
    dt = t - tlast[a]
    tlast[a] = t
    if dt <= 0.0:
        return 0.0
    d = vel.shape[1]
    if beta > 0.0:
        e = math.exp(-beta * dt)
        # 1 - e^2 directly: for beta dt ~ 1e-3 the relative rounding error is ~1e-13, and
        # for beta dt -> 0 the absolute error of the (vanishing) noise amplitude is ~1e-8 var
        sd = math.sqrt(var * max(0.0, 1.0 - e * e))
    elif diff > 0.0:
        e = 1.0
        sd = math.sqrt(2.0 * diff * dt)
    else:
        return 0.0
    k = pos[1]
    de = 0.0
    for c in range(d):
        v0 = vel[a, c]
        v1 = v0 * e + sd * z[k + c]
        vel[a, c] = v1
        de += v1 * v1 - v0 * v0
    pos[1] = k + d
    return 0.5 * mass * de


@njit(**JIT_OPTIONS)
def impact_vector(g, gnorm, u1, u2, q):
    """Fill ``q = (g.s) s`` for an impact direction ``s`` drawn with weight ``Theta(s.g)(s.g)``.

    d = 2: ``sin(theta) = 2 u1 - 1`` uniform on [-1, 1] (theta the angle between s and g), so
    ``q = cos(theta) (cos(theta) g + sin(theta) g_perp)``.
    d = 3: hard-sphere scattering is isotropic, ``g - 2 (g.s) s = |g| n`` with ``n`` uniform on
    the unit sphere (``n_z = 2 u1 - 1``, azimuth ``2 pi u2``), so ``q = (g - |g| n) / 2``.
    Both follow from ``int ds Theta(s.g)(s.g) = B_1 |g|`` (PHYSICS.md 3).
    """
    d = g.shape[0]
    if d == 2:
        st = 2.0 * u1 - 1.0
        ct = math.sqrt(max(0.0, 1.0 - st * st))
        q[0] = ct * (ct * g[0] - st * g[1])
        q[1] = ct * (ct * g[1] + st * g[0])
    else:
        nz = 2.0 * u1 - 1.0
        r = math.sqrt(max(0.0, 1.0 - nz * nz))
        ph = 2.0 * math.pi * u2
        q[0] = 0.5 * (g[0] - gnorm * r * math.cos(ph))
        q[1] = 0.5 * (g[1] - gnorm * r * math.sin(ph))
        q[2] = 0.5 * (g[2] - gnorm * nz)


@njit(**JIT_OPTIONS)
def collide(vel, a, b, q, alpha, mu_ab, mu_ba):
    """Apply the corrected inelastic collision rule (PHYSICS.md 2) to particles a, b.

    With ``q = (g.s) s``, ``g = v_a - v_b``, ``mu_ab = m_a/(m_a+m_b)``, ``mu_ba = m_b/(m_a+m_b)``:
    ``v_a' = v_a - (1+alpha) mu_ba q``,  ``v_b' = v_b + (1+alpha) mu_ab q``.
    Momentum is conserved exactly (up to rounding); the pair loses
    ``(1-alpha^2)/2 m_a m_b/(m_a+m_b) (g.s)^2``.
    Returns ``(|v_a|^2, |v_a'|^2, |v_b|^2, |v_b'|^2)`` (velocity^2 units).
    """
    d = vel.shape[1]
    ca = (1.0 + alpha) * mu_ba
    cb = (1.0 + alpha) * mu_ab
    a0 = 0.0
    a1 = 0.0
    b0 = 0.0
    b1 = 0.0
    for c in range(d):
        va = vel[a, c]
        vb = vel[b, c]
        na = va - ca * q[c]
        nb = vb + cb * q[c]
        vel[a, c] = na
        vel[b, c] = nb
        a0 += va * va
        a1 += na * na
        b0 += vb * vb
        b1 += nb * nb
    return a0, a1, b0, b1


@njit(**JIT_OPTIONS)
def _pair_rates(npairs, kpair, gmax, cum):
    """Majorant rates ``R_p = P_p K_p g_max,p`` (cumulative in ``cum``); returns the total."""
    tot = 0.0
    for p in range(npairs.shape[0]):
        tot += npairs[p] * kpair[p] * gmax[p]
        cum[p] = tot
    return tot


@njit(**JIT_OPTIONS)
def event_loop(t, t_end, vel, tlast, offsets, masses, beta, var, diff,
               pair_i, pair_j, npairs, kpair, alpha_p, gmax, gmax_seen,
               u, z, ex, pos, e_coll, w4_coll, e_bath, n_coll, n_cand, n_exceed, gmax_growth):
    """Continuous-time collision events from ``t`` until ``t_end`` (or until randoms run out).

    Uniformisation (Poisson thinning) of the Kac master equation for pair types ``p = (i, j)``:
    candidates arrive at the majorant rate ``R = sum_p P_p K_p g_max,p`` with
    ``P_p = N_i N_j`` (``N_i (N_i - 1)/2`` for ``i = j``) pairs and ``K_p = sigma_ij^(d-1) B_1 / V``
    (1/(length * time) per unit relative speed); the type is drawn with probability
    ``R_p / R``, the pair uniformly within the type, both particles are advanced exactly
    (:func:`ou_advance`) to the candidate time and the collision is accepted with probability
    ``|g| / g_max,p``.  This is exact as long as ``|g| <= g_max,p``; a candidate with
    ``|g| > g_max,p`` (a majorant exceedance, counted in ``n_exceed``) is accepted with
    probability 1 and ``g_max,p`` is raised to ``gmax_growth |g|`` from then on (the bound may
    depend on the past, so raising it is itself unbiased; only the exceeding candidate itself is
    under-weighted).

    Random numbers: uniforms ``u``, standard normals ``z``, standard exponentials ``ex``, read
    at ``pos[0], pos[1], pos[2]``.  Accumulators (updated in place): ``e_coll[i]``, ``e_bath[i]``
    energy change of species i by collisions / by the bath, ``w4_coll[i]`` change of
    ``sum |v|^4`` by collisions (for the v^4 balance of PHYSICS.md 9); ``n_coll[p]``, ``n_cand[p]``
    accepted / candidate events; ``n_exceed[p]``; ``gmax_seen[p]`` largest ``|g|`` met.

    Returns ``(t, status)``: ``REACHED_END`` with ``t = t_end`` (the pending exponential gap is
    discarded: valid by memorylessness), or ``RANDOMS_EXHAUSTED`` (call again with fresh arrays).
    """
    d = vel.shape[1]
    npt = npairs.shape[0]
    cum = np.empty(npt)
    rtot = _pair_rates(npairs, kpair, gmax, cum)
    g = np.empty(d)
    q = np.empty(d)
    nu = u.shape[0]
    nz = z.shape[0]
    nex = ex.shape[0]
    need_z = 2 * d
    while True:
        if pos[2] >= nex or pos[0] + U_PER_CANDIDATE > nu or pos[1] + need_z > nz:
            return t, RANDOMS_EXHAUSTED
        if rtot <= 0.0:
            return t_end, REACHED_END
        tn = t + ex[pos[2]] / rtot
        pos[2] += 1
        if tn >= t_end:
            return t_end, REACHED_END
        t = tn
        k = pos[0]
        # pair type
        p = 0
        if npt > 1:
            x = u[k] * rtot
            while p < npt - 1 and x >= cum[p]:
                p += 1
        k += 1
        i = pair_i[p]
        j = pair_j[p]
        oi = offsets[i]
        ni = offsets[i + 1] - oi
        a = int(u[k] * ni)
        k += 1
        if a >= ni:
            a = ni - 1
        if i == j:
            b = int(u[k] * (ni - 1))
            if b >= ni - 1:
                b = ni - 2
            if b >= a:
                b += 1
            b += oi
        else:
            oj = offsets[j]
            nj = offsets[j + 1] - oj
            b = int(u[k] * nj)
            if b >= nj:
                b = nj - 1
            b += oj
        k += 1
        a += oi
        n_cand[p] += 1
        e_bath[i] += ou_advance(vel, tlast, a, t, beta[i], var[i], diff[i], masses[i], z, pos)
        e_bath[j] += ou_advance(vel, tlast, b, t, beta[j], var[j], diff[j], masses[j], z, pos)
        g2 = 0.0
        for c in range(d):
            gc = vel[a, c] - vel[b, c]
            g[c] = gc
            g2 += gc * gc
        gn = math.sqrt(g2)
        if gn > gmax_seen[p]:
            gmax_seen[p] = gn
        accept = u[k] * gmax[p] < gn
        k += 1
        if gn > gmax[p]:
            n_exceed[p] += 1
            gmax[p] = gmax_growth * gn
            rtot = _pair_rates(npairs, kpair, gmax, cum)
        if accept:
            impact_vector(g, gn, u[k], u[k + 1], q)
            k += 2
            mi = masses[i]
            mj = masses[j]
            mu_ij = mi / (mi + mj)
            a0, a1, b0, b1 = collide(vel, a, b, q, alpha_p[p], mu_ij, 1.0 - mu_ij)
            e_coll[i] += 0.5 * mi * (a1 - a0)
            e_coll[j] += 0.5 * mj * (b1 - b0)
            w4_coll[i] += a1 * a1 - a0 * a0
            w4_coll[j] += b1 * b1 - b0 * b0
            n_coll[p] += 1
        pos[0] = k


@njit(**JIT_OPTIONS)
def synchronize(t, vel, tlast, offsets, masses, beta, var, diff, z, pos, e_bath):
    """Advance every particle to time ``t`` (exact bath propagator, :func:`ou_advance`).

    Consumes up to ``N d`` normals from ``z`` at ``pos[1]`` (the caller provides enough).
    """
    ns = offsets.shape[0] - 1
    for i in range(ns):
        for a in range(offsets[i], offsets[i + 1]):
            e_bath[i] += ou_advance(vel, tlast, a, t, beta[i], var[i], diff[i], masses[i], z, pos)


@njit(**JIT_OPTIONS)
def sample_moments(vel, offsets, masses, speed_edges_max, n_speed, comp_edges_max, n_comp,
                   moments, speed_counts, comp_counts):
    """Moments and histograms of a synchronised snapshot.

    ``moments[i] = (<|v|^2>, <|v|^4>, <|v|^6>)`` of species i (bath frame, velocity^k units).
    Histograms (added to the int64 counters) of the reduced speed ``c = |v| / sqrt(2 T_i/m_i)`` on
    ``n_speed`` equal bins of [0, speed_edges_max) and of every Cartesian component
    ``w = v_x / sqrt(T_i/m_i)`` on ``n_comp`` equal bins of [-comp_edges_max, comp_edges_max),
    where ``T_i = m_i <|v|^2>/d`` is the snapshot's own temperature (so the scaled component has
    unit variance in every snapshot, PHYSICS.md 5).  Values outside the range are not binned
    (the pdf normalisation uses the total count).
    """
    d = vel.shape[1]
    ns = offsets.shape[0] - 1
    for i in range(ns):
        s2 = 0.0
        s4 = 0.0
        s6 = 0.0
        o0 = offsets[i]
        o1 = offsets[i + 1]
        for a in range(o0, o1):
            v2 = 0.0
            for c in range(d):
                v2 += vel[a, c] * vel[a, c]
            s2 += v2
            s4 += v2 * v2
            s6 += v2 * v2 * v2
        n = o1 - o0
        m2 = s2 / n
        moments[i, 0] = m2
        moments[i, 1] = s4 / n
        moments[i, 2] = s6 / n
        if m2 <= 0.0:
            continue
        # c = |v| sqrt(d / (2 m2)),  w = v_x sqrt(d / m2)
        cs = math.sqrt(0.5 * d / m2) * n_speed / speed_edges_max
        ws = math.sqrt(d / m2)
        wscale = n_comp / (2.0 * comp_edges_max)
        for a in range(o0, o1):
            v2 = 0.0
            for c in range(d):
                vc = vel[a, c]
                v2 += vc * vc
                x = (vc * ws + comp_edges_max) * wscale
                if x >= 0.0 and x < n_comp:
                    comp_counts[i, int(x)] += 1
            x = math.sqrt(v2) * cs
            if x < n_speed:
                speed_counts[i, int(x)] += 1
