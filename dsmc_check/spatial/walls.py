"""Numba kernels of the walled box under gravity (the paper's Sec. IV; docs: docs/spatial.md#vertical-box).

Geometry: the vertical axis is the LAST coordinate (``y`` in 2-D, index ``d - 1``); the other axes
are periodic with lengths ``box[k]``.  Gravity ``g >= 0`` acts along ``-y``.  The bottom wall is
either flat at ``y = 0`` (thermal) or moves as ``Y_w(t) = A (1 + sin(omega t))`` (harmonic: the
paper's ``A sin(omega t)`` about the mean position ``y = A``, so that every coordinate stays in
``[0, L_y)`` as the engine's cells require; heights above the wall's mean position are
``y - A``); the top wall at ``y = L_y`` is flat and elastic.

Free flight between events is exact (constant acceleration):
``y(t + s) = y + v_y s - g s^2 / 2``, ``v_y(t + s) = v_y - g s``, horizontal ``x + v_x s``.
Wall collisions are found exactly within the streaming step:

* flat walls: closed-form roots of the parabola, written in the cancellation-free forms
  ``s = 2 y / (sqrt(v_y^2 + 2 g y) - v_y)`` (floor, ``v_y <= 0``), ``(v_y + sqrt(.))/g``
  (floor, ``v_y > 0``) and ``s = 2 h / (v_y + sqrt(v_y^2 - 2 g h))`` (ceiling, ``h = L_y - y``);
* harmonic wall: the first root of the gap ``f(s) = y(t+s) - Y_w(t+s)``, whose second derivative
  is bounded, ``|f''| <= M = g + A omega^2``.  Conservative advancement: from a point with gap
  ``f > 0`` and gap velocity ``f'``, the gap stays above ``f + f' u - M u^2 / 2``, so no crossing
  can occur before ``u* = (f' + sqrt(f'^2 + 2 M f)) / M`` and one advances by ``u*`` (no root can
  be skipped).  Near a transversal root the steps converge quadratically (error ``O(f^2)``);
  the root is accepted when ``f <= HARMONIC_TOL`` (1e-10 length units) with ``f' < 0``.
  A cheap test rejects most particles first: ``y(t+s)`` is concave, so if ``min(y(t), y(t+dt))
  > A`` no crossing can occur in the step.  At most ``HARMONIC_MAXIT`` advancement steps per
  search (a near-grazing approach); the search then accepts the contact (the gap is below
  ~1e-8 there) and counts it in ``n_wall_flags[1]``.

Wall laws (velocities after the collision; ``U`` uniform, ``Z`` standard normal deviates):

* thermal, mass-aware (default): flux-weighted ``P(v_y) = (m v_y / T_w) exp(-m v_y^2 / (2 T_w))``,
  i.e. ``v_y = sqrt(-2 (T_w/m) ln(1 - U))``, and ``v_x = sqrt(T_w / m) Z`` (every horizontal
  component), the wall that imposes the temperature ``T_w`` on every species;
* thermal, mass-blind (the paper's printed law): the same with ``m = 1`` for every species (it
  gives the velocity variance T_w, i.e. kinetic temperature ``m_i T_w``);
* harmonic (infinite-mass wall): ``v_y' = -alpha_w v_y + (1 + alpha_w) V_w``, ``V_w = A omega
  cos(omega t)``; horizontal components unchanged;
* top wall: elastic, ``v_y' = -v_y``.

Energy bookkeeping: the mechanical energy ``m |v|^2 / 2 + m g y`` of a particle is conserved in
free flight, so the energy the walls inject into species ``i`` is the sum of the kinetic-energy
jumps at its wall collisions, accumulated in ``e_wall[i]`` (positions do not jump at a collision;
the rare fallback that puts a particle back on the wall adds its potential-energy change too).

Random numbers: the xoshiro256** generator and ziggurat normals of ``dsmc_check.kernels``.

The module is longer than 400 lines and ``_stream_one`` longer than 80 because all the wall
kernels and their callees must live in one module (numba's cache does not track callees
elsewhere) and one particle's flight, with every wall event of a step, is one compiled loop
whose state stays in registers.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from numba import prange

from ..kernels import JIT_INLINE, JIT_OPTIONS, rng_exponential, rng_normal
from .rng import PARALLEL_OPTIONS, block_state

__all__ = ["BOTTOM_THERMAL", "BOTTOM_THERMAL_MASS_BLIND", "BOTTOM_HARMONIC", "HARMONIC_TOL",
           "HARMONIC_MAXIT", "MAX_WALL_EVENTS", "floor_time", "ceiling_time", "harmonic_time",
           "wall_position", "wall_params", "params_from_scene", "stream_walls", "check_inside",
           "mechanical_energy", "BLOCK"]

#: bottom-wall kinds (integer codes passed to the kernels)
BOTTOM_THERMAL = 0
BOTTOM_THERMAL_MASS_BLIND = 1
BOTTOM_HARMONIC = 2
#: gap below which a harmonic-wall crossing is accepted (length units)
HARMONIC_TOL = 1e-10
#: conservative-advancement steps per harmonic-wall search
HARMONIC_MAXIT = 200
#: wall events per particle and streaming step before the particle is put back on the wall
MAX_WALL_EVENTS = 64

#: particles per random stream (fixed, so results do not depend on the thread count)
BLOCK = 4096
#: layout of the mode-parameter vector ``wp`` (see :func:`wall_params`)
WP_KIND, WP_G, WP_TW, WP_AMP, WP_OMEGA, WP_ALPHA, WP_FLAGS = 0, 1, 2, 3, 4, 5, 6
WP_NFLAGS = 3

_INF = math.inf


@njit(**JIT_INLINE)
def floor_time(y, vy, g):
    """First ``s > 0`` at which ``y + vy s - g s^2/2`` reaches 0 (flat floor), ``y >= 0``.

    Cancellation-free roots (see module docstring); ``inf`` if never reached (``g = 0``,
    ``vy >= 0``); 0 for a particle on the floor moving down.
    """
    if g > 0.0:
        disc = vy * vy + 2.0 * g * max(y, 0.0)
        sq = math.sqrt(disc)
        if vy <= 0.0:
            den = sq - vy
            if den <= 0.0:
                return 0.0
            return 2.0 * max(y, 0.0) / den
        return (vy + sq) / g
    if vy < 0.0:
        return max(y, 0.0) / (-vy)
    return _INF


@njit(**JIT_INLINE)
def ceiling_time(y, vy, g, ly):
    """First ``s > 0`` at which ``y + vy s - g s^2/2`` reaches ``ly`` (``y <= ly``), or ``inf``."""
    if vy <= 0.0:
        return _INF
    h = max(ly - y, 0.0)
    disc = vy * vy - 2.0 * g * h
    if disc < 0.0:
        return _INF
    return 2.0 * h / (vy + math.sqrt(disc))


@njit(**JIT_INLINE)
def wall_position(t, amp, omega):
    """``(Y_w, V_w) = (A (1 + sin(omega t)), A omega cos(omega t))`` of the harmonic wall (its
    mean position is ``y = A``, so that the box coordinate stays in ``[0, L_y)``)."""
    ph = omega * t
    return amp * (1.0 + math.sin(ph)), amp * omega * math.cos(ph)


@njit(**JIT_INLINE)
def harmonic_time(t, y, vy, g, amp, omega, h):
    """First crossing ``s`` in ``(0, h]`` of the particle's parabola with ``A (1 + sin(omega t))``.

    Particle at ``(y, vy)`` at time ``t``, on or above the wall.  Conservative advancement with
    the bound ``|f''| <= g + A omega^2`` (module docstring).  Returns ``(s, flag)``:
    ``s = inf`` when there is no crossing in the step, ``flag = 1`` when the search stopped at
    ``HARMONIC_MAXIT`` steps (contact accepted), else 0.
    """
    yh = y + vy * h - 0.5 * g * h * h
    if min(y, yh) > 2.0 * amp:
        return _INF, 0
    mb = g + amp * omega * omega
    s = 0.0
    for _ in range(HARMONIC_MAXIT):
        yw, vw = wall_position(t + s, amp, omega)
        f = y + vy * s - 0.5 * g * s * s - yw
        fp = vy - g * s - vw
        if f <= HARMONIC_TOL and fp < 0.0:
            return s, 0
        f = max(f, 0.0)
        if mb > 0.0:
            step = (fp + math.sqrt(fp * fp + 2.0 * mb * f)) / mb
        else:
            step = _INF if fp >= 0.0 else f / (-fp)
        if step <= 0.0:
            # resting exactly on the wall with zero gap velocity: the next instant decides
            step = 1e-3 * h
        s += step
        if s > h:
            return _INF, 0
    return s, 1


@njit(**JIT_INLINE)
def _thermal_kick(vel, a, d, sd, rs, ki, wi, fi):
    """Thermal-wall re-emission of particle ``a`` with per-component deviation ``sd``
    (``sqrt(T_w/m)``, or ``sqrt(T_w)`` for the mass-blind wall): ``v_y`` Rayleigh (flux-weighted
    Maxwellian), horizontal components Gaussian.  Returns ``|v'|^2 - |v|^2``."""
    old = 0.0
    new = 0.0
    for c in range(d - 1):
        old += vel[a, c] * vel[a, c]
        v = sd * rng_normal(rs, ki, wi, fi)
        vel[a, c] = v
        new += v * v
    old += vel[a, d - 1] * vel[a, d - 1]
    vy = sd * math.sqrt(2.0 * rng_exponential(rs))
    vel[a, d - 1] = vy
    new += vy * vy
    return new - old


@njit(**JIT_INLINE)
def _stream_one(pos, vel, a, t, dt, g, box, kind, sd_wall, amp, omega, alpha_w,
                rs, ki, wi, fi, flags):
    """Advance particle ``a`` from ``t`` to ``t + dt`` with walls and gravity.

    Returns ``(de, n_hits, imp)``: the mechanical-energy jump per unit mass from the bottom wall
    (``(|v'|^2 - |v|^2)/2`` summed), the number of bottom-wall collisions and the momentum per
    unit mass it gave along +y.  ``flags`` counts
    ``[events cap reached, harmonic search cap, position clamps]``.
    """
    d = pos.shape[1]
    ly = box[d - 1]
    y = pos[a, d - 1]
    vy = vel[a, d - 1]
    rem = dt
    tt = t
    de = 0.0
    imp = 0.0
    hits = 0
    # fast path: y(t) is concave, so over the step its minimum is at an end point and its
    # maximum at the apex (if inside the step); away from both walls no root is needed
    y_end = y + vy * dt - 0.5 * g * dt * dt
    y_top = y_end if vy <= 0.0 else (y + 0.5 * vy * vy / g if (g > 0.0 and vy < g * dt)
                                     else max(y, y_end))
    y_floor = 2.0 * amp if kind == BOTTOM_HARMONIC else 0.0
    if min(y, y_end) > y_floor and max(y, y_top) < ly:
        for c in range(d - 1):
            pos[a, c] += vel[a, c] * dt
        y = y_end
        vy = vy - g * dt
        rem = 0.0
    for _ in range(MAX_WALL_EVENTS if rem > 0.0 else 0):
        if kind == BOTTOM_HARMONIC:
            sb, fl = harmonic_time(tt, y, vy, g, amp, omega, rem)
            flags[1] += fl
        else:
            sb = floor_time(y, vy, g)
        st = ceiling_time(y, vy, g, ly)
        s = min(sb, st)
        last = s > rem
        if last:
            s = rem
        for c in range(d - 1):
            pos[a, c] += vel[a, c] * s
        y = y + vy * s - 0.5 * g * s * s
        vy = vy - g * s
        tt += s
        rem -= s
        if last:
            rem = 0.0
            break
        if sb <= st:
            hits += 1
            if kind == BOTTOM_HARMONIC:
                yw, vw = wall_position(tt, amp, omega)
                y = yw
                if vy < vw:
                    vy1 = -alpha_w * vy + (1.0 + alpha_w) * vw
                    de += 0.5 * (vy1 * vy1 - vy * vy)
                    imp += vy1 - vy
                    vy = vy1
            else:
                y = 0.0
                vel[a, d - 1] = vy
                de += 0.5 * _thermal_kick(vel, a, d, sd_wall, rs, ki, wi, fi)
                imp += vel[a, d - 1] - vy
                vy = vel[a, d - 1]
        else:
            y = ly
            vy = -vy
    if rem > 0.0:
        # too many wall events in one step (a particle chattering on the wall): finish the
        # step in free flight and put it back on or above the wall, counting the energy change
        flags[0] += 1
        for c in range(d - 1):
            pos[a, c] += vel[a, c] * rem
        y1 = y + vy * rem - 0.5 * g * rem * rem
        vy1 = vy - g * rem
        tt += rem
        if kind == BOTTOM_HARMONIC:
            yw, vw = wall_position(tt, amp, omega)
        else:
            yw, vw = 0.0, 0.0
        if y1 < yw:
            de += 0.5 * (vw * vw - vy1 * vy1) + g * (yw - y1)
            imp += vw - vy1
            y1 = yw
            vy1 = vw
        y = y1
        vy = vy1
    # periodic horizontal wrap; vertical safety clamp (rounding only)
    for c in range(d - 1):
        x = pos[a, c]
        lc = box[c]
        if x < 0.0 or x >= lc:
            x -= lc * math.floor(x / lc)
            if x >= lc:
                x = 0.0
            pos[a, c] = x
    if kind == BOTTOM_HARMONIC:
        ylo, vw = wall_position(tt, amp, omega)
    else:
        ylo = 0.0
    if y < ylo or y > ly:
        flags[2] += 1
        y1 = min(max(y, ylo), ly)
        de += g * (y1 - y)
        y = y1
    if y >= ly:
        # the engine's cells need y < L_y: a particle exactly on the top wall moves down
        y = ly * (1.0 - 1e-15)
    pos[a, d - 1] = y
    vel[a, d - 1] = vy
    return de, hits, imp


def wall_params(kind, gravity, t_wall=0.0, amp=0.0, omega=0.0, alpha_w=1.0):
    """Mode-parameter vector ``wp`` of :func:`stream_walls` (layout ``WP_*``); the trailing
    ``WP_NFLAGS`` slots are diagnostic counters that the stream function adds to."""
    if kind not in (BOTTOM_THERMAL, BOTTOM_THERMAL_MASS_BLIND, BOTTOM_HARMONIC):
        raise ValueError(f"kind = {kind!r}: allowed 0 (thermal), 1 (mass-blind), 2 (harmonic)")
    wp = np.zeros(WP_FLAGS + WP_NFLAGS)
    wp[WP_KIND] = kind
    wp[WP_G] = gravity
    wp[WP_TW] = t_wall
    wp[WP_AMP] = amp
    wp[WP_OMEGA] = omega
    wp[WP_ALPHA] = alpha_w
    return wp


def params_from_scene(scene) -> np.ndarray:
    """``wp`` of :func:`stream_walls` for a scene with ``[space] boundaries = [..., "walls"]``:
    gravity, the bottom wall (thermal: T_w, mass-aware or printed; harmonic: A, omega, alpha_w;
    elastic: a harmonic wall with A = 0, alpha_w = 1); the top wall is elastic."""
    space = scene.space
    if space is None or space.boundaries[-1] != "walls":
        raise ValueError("scene has no walls: need [space] boundaries = [..., 'walls']")
    w = space.bottom_wall
    if w.kind == "thermal":
        kind = BOTTOM_THERMAL if w.mass_aware else BOTTOM_THERMAL_MASS_BLIND
        return wall_params(kind, space.gravity, t_wall=w.temperature)
    if w.kind == "harmonic":
        return wall_params(BOTTOM_HARMONIC, space.gravity, amp=w.amplitude,
                           omega=w.frequency, alpha_w=w.restitution)
    return wall_params(BOTTOM_HARMONIC, space.gravity, amp=0.0, omega=1.0, alpha_w=1.0)


@njit(**JIT_OPTIONS)
def _work_arrays(wp, spp, kind, nblk):
    """Per-species wall deviation ``sqrt(T_w/m_i)`` (``sqrt(T_w)`` mass-blind) and the zeroed
    per-block accumulators of :func:`stream_walls`."""
    ns = spp.shape[0]
    sdw = np.empty(ns)
    for i in range(ns):
        sdw[i] = math.sqrt(wp[WP_TW] if kind == BOTTOM_THERMAL_MASS_BLIND
                           else wp[WP_TW] / spp[i, 0])
    return sdw, np.zeros((nblk, ns, 3)), np.zeros((nblk, WP_NFLAGS), dtype=np.int64)


@njit(**JIT_OPTIONS)
def _stream_block(x, v, sp, blk, h, t, box, spp, kind, g, amp, omega, alpha_w, sdw, key,
                  part, pflags):
    """Stream the particles of block ``blk`` with its own random stream (``block_state``).
    Not inlined into the parallel caller, so that its small arrays stay serial allocations."""
    rs = np.empty(4, dtype=np.uint64)
    rs[0], rs[1], rs[2], rs[3] = block_state(key, blk)
    flags = np.zeros(WP_NFLAGS, dtype=np.int64)
    for p in range(blk * BLOCK, min(x.shape[0], (blk + 1) * BLOCK)):
        i = sp[p]
        de, hits, imp = _stream_one(x, v, p, t, h, g, box, kind, sdw[i], amp, omega,
                                    alpha_w, rs, _ZIG_KI, _ZIG_WI, _ZIG_FI, flags)
        part[blk, i, 0] += spp[i, 0] * de
        part[blk, i, 1] += hits
        part[blk, i, 2] += spp[i, 0] * imp
    for k in range(WP_NFLAGS):
        pflags[blk, k] = flags[k]


@njit(**PARALLEL_OPTIONS)
def stream_walls(x, v, sp, h, t, box, spp, wp, key, acc):
    """Stream function of the walled box (interface: dsmc_check/spatial/engine.py).

    Every particle flies from ``t`` to ``t + h`` under gravity ``wp[WP_G]`` with the bottom
    wall ``wp[WP_KIND]`` and the elastic top wall at ``box[d-1]`` (module docstring); the
    horizontal axes are periodic.  No bath (the walled box of the paper's Sec. IV has none).
    Adds per species ``acc[i, 1]`` the energy injected by the bottom wall, ``acc[i, 2]`` its
    collisions and ``acc[i, 3]`` the impulse it gives along +y; adds to the diagnostic counters
    ``wp[WP_FLAGS:]`` (event caps, harmonic search caps, rounding clamps).
    """
    n = x.shape[0]
    ns = spp.shape[0]
    kind = int(wp[WP_KIND])
    g = wp[WP_G]
    amp = wp[WP_AMP]
    omega = wp[WP_OMEGA]
    alpha_w = wp[WP_ALPHA]
    nblk = (n + BLOCK - 1) // BLOCK
    # work arrays from a serial helper: in a parallel=True function numba turns np.zeros into
    # parallel loops, each starting the thread pool (measured: tens of ms per call on a busy
    # 2-core machine, more than the flight of 2000 particles)
    sdw, part, pflags = _work_arrays(wp, spp, kind, nblk)
    if nblk == 1:
        # one block: no parallel region (its start-up costs more than the block itself)
        _stream_block(x, v, sp, 0, h, t, box, spp, kind, g, amp, omega, alpha_w, sdw, key,
                      part, pflags)
    else:
        for blk in prange(nblk):
            _stream_block(x, v, sp, blk, h, t, box, spp, kind, g, amp, omega, alpha_w, sdw,
                          key, part, pflags)
    for blk in range(nblk):
        for i in range(ns):
            acc[i, 1] += part[blk, i, 0]
            acc[i, 2] += part[blk, i, 1]
            acc[i, 3] += part[blk, i, 2]
        for k in range(WP_NFLAGS):
            wp[WP_FLAGS + k] += pflags[blk, k]


@njit(**JIT_OPTIONS)
def check_inside(x, t, box, wp, tol):
    """Number of particles outside the box at time ``t`` (beyond ``tol``; above the moving
    wall for the harmonic kind)."""
    d = x.shape[1]
    ly = box[d - 1]
    ylo = 0.0
    if int(wp[WP_KIND]) == BOTTOM_HARMONIC:
        ylo, _ = wall_position(t, wp[WP_AMP], wp[WP_OMEGA])
    bad = 0
    for a in range(x.shape[0]):
        out = x[a, d - 1] < ylo - tol or x[a, d - 1] >= ly + tol
        for c in range(d - 1):
            out = out or x[a, c] < 0.0 or x[a, c] >= box[c]
        bad += out
    return bad


@njit(**JIT_OPTIONS)
def mechanical_energy(x, v, sp, spp, g, out):
    """``out[i] = sum_a (m_i |v_a|^2 / 2 + m_i g y_a)`` over species i (energy units)."""
    d = x.shape[1]
    out[:] = 0.0
    for a in range(x.shape[0]):
        i = sp[a]
        v2 = 0.0
        for c in range(d):
            v2 += v[a, c] * v[a, c]
        out[i] += spp[i, 0] * (0.5 * v2 + g * x[a, d - 1])


def _tables():
    from ..kernels import ziggurat_tables
    return ziggurat_tables()


_ZIG_KI, _ZIG_WI, _ZIG_FI = _tables()
