"""Numba kernels of the homogeneous DSMC (all ``@njit``, one set of JIT options).

Physics: ``docs/physics.md#collision-rule (corrected binary collision rule), section 4 (exact
Ornstein-Uhlenbeck bath update), section 5 (observables).  Units are the scene's reduced units
(``T_b``, reference mass and diameter; velocities in sqrt(T_b / reference mass)).

State layout: one flat float64 array ``state`` of shape (N, d + 1), particles of species ``i``
stored contiguously in ``offsets[i]:offsets[i+1]``; ``state[a, :d]`` is the velocity in the bath
frame and ``state[a, d]`` the time of the particle's last update (one cache line per particle).
A particle is only advanced to the current time when it is drawn as a collision candidate or
when the whole system is sampled; the bath is integrated exactly over the elapsed interval
(no time step, no splitting error).

Random numbers: an explicit generator state ``rs`` (4 x uint64, xoshiro256**, Blackman & Vigna,
"Scrambled linear pseudorandom number generators", ACM TOMS 47 (2021)) is passed to every
kernel; the driver seeds one state per fixed chunk of work from ``numpy.random.SeedSequence``,
so a run is reproducible bit for bit.  Normal deviates by the ziggurat method (Marsaglia & Tsang,
J. Stat. Softw. 5(8), 2000; 256 layers, independent bits for layer, sign and abscissa as in
Doornik's 2005 correction); its tables are explicit arguments built by :func:`ziggurat_tables`.
(Measured on the 2-core development machine: drawing the numbers inside the kernel is about 4x
cheaper than pre-drawing numpy arrays, which cost more than the collisions themselves.)
All kernels and their callees live in this module (numba's cache does not track callees in other
modules).  The module is longer than 400 lines because of that rule, and ``event_loop`` is longer
than 80 lines because it keeps the generator state and the pair bookkeeping in local variables
(registers) through the whole loop; split into calls, the state would round-trip through
memory on every candidate.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The one set of JIT options of the package (cache, numpy error model, no fastmath).
JIT_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)
#: The same options plus numba-IR inlining, for the small per-event helpers.  Without it, a helper
#: that LLVM declines to inline is called with reference-counted array arguments (two atomic
#: operations per call): measured 50 ns instead of 2.5 ns per normal deviate.
JIT_INLINE = dict(JIT_OPTIONS, inline="always")

_ZIG_R = 3.6541528853610088    # right edge of the base layer (256 layers)
_ZIG_V = 0.00492867323399      # area of each layer


def ziggurat_tables():
    """Tables ``(ki, wi, fi)`` of the 256-layer normal ziggurat (f(x) = exp(-x^2/2)).

    Layer edges ``x_0 = V/f(R)``, ``x_1 = R``, ``x_{i+1} = f^-1(V/x_i + f(x_i))``, ``x_256 = 0``;
    ``ki[i] = floor(2^52 x_{i+1}/x_i)`` (int64), ``wi[i] = x_i / 2^52``, ``fi[i] = f(x_i)``
    (257 entries, ``fi[256] = 1``).
    """
    f = lambda x: math.exp(-0.5 * x * x)  # noqa: E731
    x = [_ZIG_V / f(_ZIG_R), _ZIG_R]
    for i in range(1, 255):
        x.append(math.sqrt(-2.0 * math.log(_ZIG_V / x[i] + f(x[i]))))
    x.append(0.0)
    x = np.array(x)
    two52 = float(2 ** 52)
    ki = np.array([int(two52 * x[i + 1] / x[i]) for i in range(256)], dtype=np.int64)
    wi = x[:256] / two52
    fi = np.exp(-0.5 * x * x)
    return ki, wi, fi


def seed_state(seed_sequence) -> np.ndarray:
    """xoshiro256** state (4 x uint64) from a ``numpy.random.SeedSequence`` (never all zero)."""
    st = seed_sequence.generate_state(4, dtype=np.uint64)
    if not np.any(st):
        st[0] = np.uint64(0x9E3779B97F4A7C15)
    return st


@njit(**JIT_INLINE)
def rng_next(rs):
    """Next 64 random bits of the xoshiro256** generator with state ``rs`` (updated in place)."""
    result, rs[0], rs[1], rs[2], rs[3] = _xo_next(rs[0], rs[1], rs[2], rs[3])
    return result


@njit(**JIT_INLINE)
def rng_uniform(rs):
    """Uniform deviate on [0, 1) with 53 random bits."""
    return float(rng_next(rs) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(**JIT_INLINE)
def rng_exponential(rs):
    """Standard exponential deviate ``-ln(1 - U)``, U uniform on [0, 1)."""
    return -math.log(1.0 - rng_uniform(rs))


@njit(**JIT_INLINE)
def rng_normal(rs, ki, wi, fi):
    """Standard normal deviate (256-layer ziggurat, tables from :func:`ziggurat_tables`).

    ``ki`` int64, ``wi``, ``fi`` float64.  About 98.5% of the calls take the fast path (one
    64-bit draw: 8 bits layer, 1 bit sign, 52 bits abscissa).  The tail beyond R uses
    Marsaglia's (1964) exact method; it is written as a state of the single loop (no nested
    loop), which keeps numba's code for the fast path tight.
    """
    tail = False
    neg = False
    while True:
        if tail:
            xx = -math.log(1.0 - rng_uniform(rs)) / _ZIG_R
            yy = -math.log(1.0 - rng_uniform(rs))
            if yy + yy > xx * xx:
                return -(_ZIG_R + xx) if neg else _ZIG_R + xx
            continue
        r = rng_next(rs)
        idx = np.int64(r & np.uint64(0xFF))
        neg = ((r >> np.uint64(8)) & np.uint64(1)) != np.uint64(0)
        rabs = np.int64(r >> np.uint64(12))
        x = rabs * wi[idx]
        if rabs < ki[idx]:
            return -x if neg else x
        if idx == 0:
            tail = True
            continue
        if fi[idx] + rng_uniform(rs) * (fi[idx + 1] - fi[idx]) < math.exp(-0.5 * x * x):
            return -x if neg else x


@njit(**JIT_INLINE)
def _xo_next(s0, s1, s2, s3):
    """xoshiro256** step on a state held in local variables (kept in registers by LLVM, unlike
    the array ``rs``): returns ``(bits, s0, s1, s2, s3)``; same sequence as :func:`rng_next`."""
    x = s1 * np.uint64(5)
    x = (x << np.uint64(7)) | (x >> np.uint64(57))
    result = x * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << np.uint64(45)) | (s3 >> np.uint64(19))
    return result, s0, s1, s2, s3


@njit(**JIT_INLINE)
def _xo_uniform(s0, s1, s2, s3):
    """Uniform on [0, 1) (53 bits) from a register state: ``(u, s0, s1, s2, s3)``."""
    r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
    return float(r >> np.uint64(11)) * (1.0 / 9007199254740992.0), s0, s1, s2, s3


@njit(**JIT_INLINE)
def _xo_below(r32, n, s0, s1, s2, s3):
    """Exactly uniform integer in [0, n) (1 <= n < 2^32) from the 32 random bits ``r32``
    (uint64 below 2^32) by Lemire's multiply-and-reject method (ACM TOMACS 29 (2019) 3);
    fresh 32-bit words are drawn only on the rare rejection (probability < n / 2^32).
    Returns ``(k, s0, s1, s2, s3)``."""
    nn = np.uint64(n)
    m = r32 * nn
    lo = m & np.uint64(0xFFFFFFFF)
    if lo < nn:
        thr = (np.uint64(0x100000000) - nn) % nn
        while lo < thr:
            r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
            m = (r >> np.uint64(32)) * nn
            lo = m & np.uint64(0xFFFFFFFF)
    return np.int64(m >> np.uint64(32)), s0, s1, s2, s3


@njit(**JIT_INLINE)
def _xo_normal(s0, s1, s2, s3, ki, wi, fi):
    """Standard normal from a register state: same ziggurat as :func:`rng_normal` (same
    sequence for the same state); returns ``(z, s0, s1, s2, s3)``."""
    tail = False
    neg = False
    while True:
        if tail:
            u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            xx = -math.log(1.0 - u) / _ZIG_R
            u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            yy = -math.log(1.0 - u)
            if yy + yy > xx * xx:
                return (-(_ZIG_R + xx) if neg else _ZIG_R + xx), s0, s1, s2, s3
            continue
        r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
        idx = np.int64(r & np.uint64(0xFF))
        neg = ((r >> np.uint64(8)) & np.uint64(1)) != np.uint64(0)
        rabs = np.int64(r >> np.uint64(12))
        x = rabs * wi[idx]
        if rabs < ki[idx]:
            return (-x if neg else x), s0, s1, s2, s3
        if idx == 0:
            tail = True
            continue
        u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
        if fi[idx] + u * (fi[idx + 1] - fi[idx]) < math.exp(-0.5 * x * x):
            return (-x if neg else x), s0, s1, s2, s3


@njit(**JIT_INLINE)
def ou_factors(beta, var, diff, dt):
    """``(e, sd)`` of the exact bath update over ``dt`` per Cartesian component,
    ``v <- e v + sd xi`` (docs/physics.md#heat-bath): friction bath ``e = e^(-beta dt)``,
    ``sd = sqrt(var (1 - e^2))``; white noise (``beta = 0``) ``e = 1``, ``sd = sqrt(2 D dt)``
    (0 without a bath).  For beta dt ~ 1e-3 computing 1 - e^2 directly has a relative rounding
    error ~1e-13, and for beta dt -> 0 the absolute error of the (vanishing) noise amplitude is
    ~1e-8 sqrt(var)."""
    if beta > 0.0:
        e = math.exp(-beta * dt)
        return e, math.sqrt(var * max(0.0, 1.0 - e * e))
    return 1.0, math.sqrt(2.0 * diff * dt)


@njit(**JIT_INLINE)
def ou_decay(beta, dt):
    """``(e, sqrt(1 - e^2), 1 - e)`` with ``e = e^(-beta dt)`` (expm1, accurate for small beta dt):
    the factors of the anisotropic / forced bath update (:func:`ou_advance_general`)."""
    one_e = -math.expm1(-beta * dt)
    return 1.0 - one_e, math.sqrt(max(0.0, -math.expm1(-2.0 * beta * dt))), one_e


@njit(**JIT_INLINE)
def ou_advance_general(state, a, t, beta, sqvar, drift, mass, rs, ki, wi, fi):
    """Exact bath update of particle ``a`` with a per-axis bath temperature and a constant force.

    Langevin equation per Cartesian component k (docs/physics.md#anisotropy, recipe 1 or 2 with
    ``beta = beta_i``): ``dv_k = (F_k / m - beta v_k) dt + sqrt(2 beta T_k / m) dW``, solved
    exactly over ``dt``: ``v_k <- e v_k + u_k (1 - e) + sqrt(T_k/m) sqrt(1 - e^2) xi``,
    ``e = e^(-beta dt)``, ``u_k = F_k / (m beta)`` the drift velocity (``drift[k]``),
    ``sqvar[k] = sqrt(T_k / m)``.  Returns the kinetic-energy change (work of the bath and of
    the force together).
    """
    d = state.shape[1] - 1
    dt = t - state[a, d]
    state[a, d] = t
    if dt <= 0.0 or beta <= 0.0:
        return 0.0
    e, f, one_e = ou_decay(beta, dt)
    de = 0.0
    for c in range(d):
        v0 = state[a, c]
        v1 = v0 * e + drift[c] * one_e + f * sqvar[c] * rng_normal(rs, ki, wi, fi)
        state[a, c] = v1
        de += v1 * v1 - v0 * v0
    return 0.5 * mass * de


@njit(**JIT_INLINE)
def ou_advance(state, a, t, beta, var, diff, mass, rs, ki, wi, fi):
    """Advance particle ``a`` from its last-update time ``state[a, d]`` to ``t`` exactly.

    Friction bath (recipes 1, 2; docs/physics.md#heat-bath), per Cartesian component:
    ``v <- v e^(-beta dt) + sqrt(var (1 - e^(-2 beta dt))) xi``, ``var = D/beta = T_b/m``.
    White noise (``beta = 0``, ``diff = D > 0``): ``v <- v + sqrt(2 D dt) xi``.
    No bath: free flight (velocity unchanged).  ``xi`` standard normals from ``rs``.
    Returns the kinetic-energy change ``m/2 (|v'|^2 - |v|^2)`` (energy units).
    """
    d = state.shape[1] - 1
    dt = t - state[a, d]
    state[a, d] = t
    if dt <= 0.0 or (beta <= 0.0 and diff <= 0.0):
        return 0.0
    e, sd = ou_factors(beta, var, diff, dt)
    de = 0.0
    for c in range(d):
        v0 = state[a, c]
        v1 = v0 * e + sd * rng_normal(rs, ki, wi, fi)
        state[a, c] = v1
        de += v1 * v1 - v0 * v0
    return 0.5 * mass * de


@njit(**JIT_INLINE)
def impact_vector(g, gnorm, u1, u2, q):
    """Fill ``q = (g.s) s`` for an impact direction ``s`` drawn with weight ``Theta(s.g)(s.g)``.

    d = 2: ``sin(theta) = 2 u1 - 1`` uniform on [-1, 1] (theta the angle between s and g), so
    ``q = cos(theta) (cos(theta) g + sin(theta) g_perp)``.
    d = 3: hard-sphere scattering is isotropic, ``g - 2 (g.s) s = |g| n`` with ``n`` uniform on
    the unit sphere (``n_z = 2 u1 - 1``, azimuth ``2 pi u2``), so ``q = (g - |g| n) / 2``.
    Both follow from ``int ds Theta(s.g)(s.g) = B_1 |g|`` (docs/physics.md#collision-integral).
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


@njit(**JIT_INLINE)
def apply_rule(vel, a, b, q, ca, cb, d):
    """The velocity update of the corrected rule, shared by every DSMC of the project:
    ``v_a' = v_a - ca q``, ``v_b' = v_b + cb q`` on the first ``d`` columns of ``vel``
    (``ca = (1+alpha) m_b/(m_a+m_b)``, ``cb = (1+alpha) m_a/(m_a+m_b)``; docs/physics.md#collision-rule).
    Returns ``(|v_a|^2, |v_a'|^2, |v_b|^2, |v_b'|^2)`` (velocity^2 units)."""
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


@njit(**JIT_INLINE)
def collide(state, a, b, q, alpha, mu_ab, mu_ba):
    """Apply the corrected inelastic collision rule (docs/physics.md#collision-rule) to particles a, b.

    With ``q = (g.s) s``, ``g = v_a - v_b``, ``mu_ab = m_a/(m_a+m_b)``, ``mu_ba = m_b/(m_a+m_b)``:
    ``v_a' = v_a - (1+alpha) mu_ba q``,  ``v_b' = v_b + (1+alpha) mu_ab q``.
    Momentum is conserved exactly (up to rounding); the pair loses
    ``(1-alpha^2)/2 m_a m_b/(m_a+m_b) (g.s)^2``.
    ``state`` is (N, d + 1) (velocities in the first d columns).
    Returns ``(|v_a|^2, |v_a'|^2, |v_b|^2, |v_b'|^2)`` (velocity^2 units).
    """
    return apply_rule(state, a, b, q, (1.0 + alpha) * mu_ba, (1.0 + alpha) * mu_ab,
                      state.shape[1] - 1)


@njit(**JIT_OPTIONS)
def _pair_rates(npairs, kpair, gmax, cum):
    """Majorant rates ``R_p = P_p K_p g_max,p`` (cumulative in ``cum``); returns the total."""
    tot = 0.0
    for p in range(npairs.shape[0]):
        tot += npairs[p] * kpair[p] * gmax[p]
        cum[p] = tot
    return tot


@njit(**JIT_OPTIONS)
def _speed_bound(state, offsets, vmax2):
    """``vmax2[i] = max |v|^2`` over the particles of species i (the exact bound of free flight)."""
    d = state.shape[1] - 1
    for i in range(offsets.shape[0] - 1):
        m = 0.0
        for a in range(offsets[i], offsets[i + 1]):
            v2 = 0.0
            for c in range(d):
                v2 += state[a, c] * state[a, c]
            if v2 > m:
                m = v2
        vmax2[i] = m


@njit(**JIT_OPTIONS)
def _raise_to_speed_bound(species, pair_i, pair_j, vmax2, gmax, n_raise, growth):
    """Raise ``g_max,p >= growth (v_max,i + v_max,j)`` for every pair type p that contains
    ``species`` (all types if ``species < 0``) wherever ``v_max,i + v_max,j > g_max,p``;
    returns True if a bound changed."""
    changed = False
    for p in range(pair_i.shape[0]):
        if species >= 0 and pair_i[p] != species and pair_j[p] != species:
            continue
        need = math.sqrt(vmax2[pair_i[p]]) + math.sqrt(vmax2[pair_j[p]])
        if need > gmax[p]:
            gmax[p] = growth * need
            n_raise[p] += 1
            changed = True
    return changed


@njit(**JIT_OPTIONS)
def event_loop(t, t_end, state, offsets, masses, beta, var, diff, sqvar, drift, general,
               pair_i, pair_j, npairs, kpair, alpha_p, gmax, gmax_seen, rs, ki, wi, fi,
               e_coll, w4_coll, e_bath, n_coll, n_cand, n_exceed, n_raise, gmax_growth):
    """Continuous-time collision events from ``t`` until ``t_end``; returns ``t_end``.

    Uniformisation (Poisson thinning) of the Kac master equation for pair types ``p = (i, j)``:
    candidates arrive at the majorant rate ``R = sum_p P_p K_p g_max,p`` with
    ``P_p = N_i N_j`` (``N_i (N_i - 1)/2`` for ``i = j``) pairs and ``K_p = sigma_ij^(d-1) B_1 / V``
    (1/(length * time) per unit relative speed); the type is drawn with probability
    ``R_p / R``, the pair uniformly within the type, and the candidate is accepted if
    ``U g_max,p < |g(t)|`` (U uniform), ``g(t)`` the relative velocity at the candidate time.
    This is exact as long as ``|g| <= g_max,p`` holds for every pair at every time; ``g_max``
    may depend on the past (a predictable bound), so raising it at an event time and drawing
    the next candidate gap with the new rate (memorylessness) keeps it exact.

    Both particles are advanced exactly to t (:func:`ou_advance`, inlined; with per-axis bath
    temperatures or forces, ``general``, as :func:`ou_advance_general`) for every candidate;
    when no species has a bath (free flight between collisions) nothing is advanced and no
    noise is drawn.

    Speed (per candidate, 2-core Xeon development machine): the xoshiro256** state is held in
    local variables (registers) inside the loop and written back to ``rs`` at the end (the same
    sequence as :func:`rng_next`); the pair type is found branch-free; both members come from
    one 64-bit word, 32 bits each, exactly uniform by Lemire's multiply-and-reject method.

    Majorant, no bath (free flight): velocities change only in collisions, so the largest
    speed per species ``v_max,i`` is known exactly; ``g_max,p >= v_max,i + v_max,j`` is enforced
    at the start and after every collision that sets a new ``v_max`` (raised to
    ``gmax_growth (v_max,i + v_max,j)``, counted in ``n_raise``): ``|g| <= g_max`` always holds
    and the selection is exact; ``n_exceed`` stays 0.
    Majorant with a bath: the Gaussian bath noise is unbounded, so no finite bound holds with
    certainty.  A candidate with ``|g| > g_max,p`` (counted in ``n_exceed``) is accepted with
    probability ``min(1, |g|/g_max,p) = 1`` and ``g_max,p`` is raised to ``gmax_growth |g|``
    before the next candidate gap is drawn (the stream restarts at this time with the new
    rate).  The run is then an exact simulation of the Kac process with the collision kernel
    ``min(|g|, g_max,p(t))``; it differs from ``|g|`` only for pairs beyond the bound
    (7 thermal widths, measured about 1.5e-9 of the candidates), and is raised wherever such a
    pair is met.  The candidate gap pending at ``t_end`` is discarded (memorylessness).

    Accumulators (updated in place): ``e_coll[i]``, ``e_bath[i]`` energy change of species i by
    collisions / by the bath, ``w4_coll[i]`` change of ``sum |v|^4`` by collisions (v^4 balance,
    docs/physics.md#exact-identities); ``n_coll[p]``, ``n_cand[p]`` accepted / candidate events; ``n_exceed[p]``,
    ``n_raise[p]``; ``gmax_seen[p]`` largest ``|g|`` met.
    """
    d = state.shape[1] - 1
    npt = npairs.shape[0]
    nsp = beta.shape[0]
    cum = np.empty(npt)
    g = np.empty(d)
    q = np.empty(d)
    # no bath for any species: free flight between collisions, no noise to draw
    nobath = True
    for k in range(nsp):
        if beta[k] > 0.0 or diff[k] > 0.0:
            nobath = False
    vmax2 = np.zeros(nsp)
    if nobath:
        _speed_bound(state, offsets, vmax2)
        _raise_to_speed_bound(-1, pair_i, pair_j, vmax2, gmax, n_raise, gmax_growth)
    rtot = _pair_rates(npairs, kpair, gmax, cum)
    if rtot <= 0.0:
        return t_end
    s0 = rs[0]
    s1 = rs[1]
    s2 = rs[2]
    s3 = rs[3]
    mask32 = np.uint64(0xFFFFFFFF)
    while True:
        u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
        t = t - math.log(1.0 - u) / rtot
        if t >= t_end:
            break
        # pair type, branch-free (the loop exit of a linear search is mispredicted often)
        u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
        x = u * rtot
        p = 0
        for k in range(npt - 1):
            p += x >= cum[k]
        i = pair_i[p]
        j = pair_j[p]
        oi = offsets[i]
        oj = offsets[j]
        same = np.int64(i == j)
        # both members from one 64-bit word (32 bits each, exact by Lemire's method); for
        # i == j the second is drawn among the other N_i - 1 particles, branch-free
        r, s0, s1, s2, s3 = _xo_next(s0, s1, s2, s3)
        a, s0, s1, s2, s3 = _xo_below(r >> np.uint64(32), offsets[i + 1] - oi, s0, s1, s2, s3)
        b, s0, s1, s2, s3 = _xo_below(r & mask32, offsets[j + 1] - oj - same, s0, s1, s2, s3)
        b += oj + same * np.int64(b >= a)
        a += oi
        n_cand[p] += 1
        mi = masses[i]
        mj = masses[j]
        if nobath:
            g2 = 0.0
            for c in range(d):
                gc = state[a, c] - state[b, c]
                g[c] = gc
                g2 += gc * gc
        elif general:
            # per-axis bath temperatures and constant forces (as ou_advance_general)
            ea, fa, oa = ou_decay(beta[i], t - state[a, d])
            eb, fb, ob = ou_decay(beta[j], t - state[b, d])
            dea = 0.0
            deb = 0.0
            g2 = 0.0
            for c in range(d):
                va0 = state[a, c]
                vb0 = state[b, c]
                za, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                zb, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                va1 = ea * va0 + drift[i, c] * oa + fa * sqvar[i, c] * za
                vb1 = eb * vb0 + drift[j, c] * ob + fb * sqvar[j, c] * zb
                state[a, c] = va1
                state[b, c] = vb1
                dea += va1 * va1 - va0 * va0
                deb += vb1 * vb1 - vb0 * vb0
                gc = va1 - vb1
                g[c] = gc
                g2 += gc * gc
            state[a, d] = t
            state[b, d] = t
            e_bath[i] += 0.5 * mi * dea
            e_bath[j] += 0.5 * mj * deb
        else:
            # advance both particles to t with the exact OU propagator (as ou_advance)
            ea, sda = ou_factors(beta[i], var[i], diff[i], t - state[a, d])
            eb, sdb = ou_factors(beta[j], var[j], diff[j], t - state[b, d])
            dea = 0.0
            deb = 0.0
            g2 = 0.0
            for c in range(d):
                va0 = state[a, c]
                vb0 = state[b, c]
                za, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                zb, s0, s1, s2, s3 = _xo_normal(s0, s1, s2, s3, ki, wi, fi)
                va1 = ea * va0 + sda * za
                vb1 = eb * vb0 + sdb * zb
                state[a, c] = va1
                state[b, c] = vb1
                dea += va1 * va1 - va0 * va0
                deb += vb1 * vb1 - vb0 * vb0
                gc = va1 - vb1
                g[c] = gc
                g2 += gc * gc
            state[a, d] = t
            state[b, d] = t
            e_bath[i] += 0.5 * mi * dea
            e_bath[j] += 0.5 * mj * deb
        gn = math.sqrt(g2)
        if gn > gmax_seen[p]:
            gmax_seen[p] = gn
        if gn > gmax[p]:
            n_exceed[p] += 1
            gmax[p] = gmax_growth * gn
            rtot = _pair_rates(npairs, kpair, gmax, cum)
            accept = True
        else:
            u, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            accept = u * gmax[p] < gn
        if accept:
            u1, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            u2 = 0.0
            if d == 3:
                u2, s0, s1, s2, s3 = _xo_uniform(s0, s1, s2, s3)
            impact_vector(g, gn, u1, u2, q)
            mu_ij = mi / (mi + mj)
            a0, a1, b0, b1 = collide(state, a, b, q, alpha_p[p], mu_ij, 1.0 - mu_ij)
            e_coll[i] += 0.5 * mi * (a1 - a0)
            e_coll[j] += 0.5 * mj * (b1 - b0)
            w4_coll[i] += a1 * a1 - a0 * a0
            w4_coll[j] += b1 * b1 - b0 * b0
            n_coll[p] += 1
            if nobath and (a1 > vmax2[i] or b1 > vmax2[j]):
                changed = False
                if a1 > vmax2[i]:
                    vmax2[i] = a1
                    changed |= _raise_to_speed_bound(i, pair_i, pair_j, vmax2, gmax, n_raise,
                                                     gmax_growth)
                if b1 > vmax2[j]:
                    vmax2[j] = b1
                    changed |= _raise_to_speed_bound(j, pair_i, pair_j, vmax2, gmax, n_raise,
                                                     gmax_growth)
                if changed:
                    rtot = _pair_rates(npairs, kpair, gmax, cum)
    rs[0] = s0
    rs[1] = s1
    rs[2] = s2
    rs[3] = s3
    return t_end


@njit(**JIT_OPTIONS)
def synchronize(t, state, offsets, masses, beta, var, diff, rs, ki, wi, fi, e_bath):
    """Advance every particle to time ``t`` (exact bath propagator, :func:`ou_advance`)."""
    ns = offsets.shape[0] - 1
    for i in range(ns):
        for a in range(offsets[i], offsets[i + 1]):
            e_bath[i] += ou_advance(state, a, t, beta[i], var[i], diff[i], masses[i],
                                    rs, ki, wi, fi)


@njit(**JIT_OPTIONS)
def synchronize_general(t, state, offsets, masses, beta, sqvar, drift, rs, ki, wi, fi, e_bath):
    """Advance every particle to time ``t`` with per-axis bath temperatures and forces
    (:func:`ou_advance_general`)."""
    ns = offsets.shape[0] - 1
    for i in range(ns):
        for a in range(offsets[i], offsets[i + 1]):
            e_bath[i] += ou_advance_general(state, a, t, beta[i], sqvar[i], drift[i], masses[i],
                                            rs, ki, wi, fi)


@njit(**JIT_OPTIONS)
def sample_moments(state, offsets, shift, speed_edges_max, n_speed, comp_edges_max, n_comp,
                   moments, speed_counts, comp_counts):
    """Moments and histograms of a synchronised snapshot (``state`` as in :func:`event_loop`).

    ``moments[i] = (<|w|^2>, <|w|^4>, <|w|^6>)`` of species i with ``w = v - shift[i]``
    (velocity^k units): ``shift`` zero gives bath-frame moments (bit for bit: ``v - 0.0 = v``),
    the species' mean velocity ``u_i`` gives peculiar moments (docs/physics.md#observables).
    Histograms (added to the int64 counters) of the reduced speed ``c = |v| / sqrt(2 T_i/m_i)`` on
    ``n_speed`` equal bins of [0, speed_edges_max) and of every Cartesian component
    ``w = v_x / sqrt(T_i/m_i)`` on ``n_comp`` equal bins of [-comp_edges_max, comp_edges_max),
    where ``T_i = m_i <|v|^2>/d`` is the snapshot's own temperature (so the scaled component has
    unit variance in every snapshot, docs/physics.md#observables).  Values outside the range are not binned
    (the pdf normalisation uses the total count).
    """
    d = state.shape[1] - 1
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
                w = state[a, c] - shift[i, c]
                v2 += w * w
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
                vc = state[a, c] - shift[i, c]
                v2 += vc * vc
                x = (vc * ws + comp_edges_max) * wscale
                if x >= 0.0 and x < n_comp:
                    comp_counts[i, int(x)] += 1
            x = math.sqrt(v2) * cs
            if x < n_speed:
                speed_counts[i, int(x)] += 1
