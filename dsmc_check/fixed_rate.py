"""Homogeneous DSMC with the paper's fixed-rate collision rule (partner among all particles).

The paper's DSMC (Sec. III B, after Baldassarri et al.): every particle initiates collisions at
the fixed rate ``1/tau_c`` whatever its speed, and picks its partner among the other particles
with probability proportional to the relative speed ``|g|``.  In continuous time (no step, as the
homogeneous hard-sphere DSMC of :mod:`dsmc_check.homogeneous`): initiations form a Poisson
process of total rate ``N / tau_c``, the initiator is uniform among the N particles, the partner
is drawn uniformly among the N - 1 others and accepted with probability ``|g| / G_i``
(rejection sampling of "proportional to |g|"; ``G_i = MAJORANT_SIGMAS * max_j
sqrt(T_i/m_i + T_j/m_j)`` for initiator species i, raised, and the candidate accepted, where a
|g| exceeds it, exactly as the hard-sphere kernel's majorant; exceedances are counted).  The bath
is the exact Ornstein-Uhlenbeck propagator applied lazily per particle (dsmc_check.kernels).

Each particle thus takes part in collisions at the mean rate ``2 / tau_c`` (as initiator and as
partner); the effective pair kernel is ``|g| (1/gbar(v) + 1/gbar(w)) / (N tau_c)``,
``gbar(v) = <|v - w|>_w`` (docs/spatial.md), not the hard-sphere ``|g|``.  ``tau_c`` is the scene's
``[collisions] collision_time`` when its rule is "fixed_rate", else the scene's hard-sphere mean
free time (or the ``collision_time`` argument of :func:`run`).

Front door: :func:`run`, the signature of :func:`dsmc_check.homogeneous.run` (plus the optional
``collision_time``); the dataset is built by the homogeneous driver's code (same variables).
"""
from __future__ import annotations

import math
import sys
import time as _time

import numpy as np
from numba import njit

from kinetic.progress import Bar

from . import homogeneous as H
from . import kernels as K
from .sampling import MAJORANT_SIGMAS, initial_temperatures

__all__ = ["run", "fixed_rate_loop", "rule_collision_time"]


@njit(**K.JIT_INLINE)
def _species_of(a, offsets):
    i = 0
    while a >= offsets[i + 1]:
        i += 1
    return i


@njit(**K.JIT_OPTIONS)
def fixed_rate_loop(t, t_end, state, offsets, masses, beta, var, diff, alpha, pair_of, gmaj,
                    rate, rs, ki, wi, fi, e_coll, w4_coll, e_bath, n_coll, n_init, n_cand,
                    n_exceed, growth):
    """Fixed-rate events from ``t`` to ``t_end`` (module docstring); ``state`` (N, d + 1) as in
    dsmc_check.kernels.event_loop; ``rate = N / tau_c``; ``alpha`` (S, S); ``pair_of`` (S, S)
    pair-type index; ``gmaj`` (S,) majorants of |g| per initiator species (raised in place).
    Accumulators: ``e_coll``, ``w4_coll``, ``e_bath`` (S,), ``n_coll`` (P,), ``n_init`` (S,),
    ``n_cand``, ``n_exceed`` (1,)."""
    d = state.shape[1] - 1
    n = state.shape[0]
    g = np.empty(d)
    q = np.empty(d)
    while True:
        t -= math.log(1.0 - K.rng_uniform(rs)) / rate
        if t >= t_end:
            break
        a = min(n - 1, int(K.rng_uniform(rs) * n))
        i = _species_of(a, offsets)
        n_init[i] += 1
        e_bath[i] += K.ou_advance(state, a, t, beta[i], var[i], diff[i], masses[i], rs, ki, wi,
                                  fi)
        while True:
            b = min(n - 2, int(K.rng_uniform(rs) * (n - 1)))
            b += np.int64(b >= a)
            j = _species_of(b, offsets)
            e_bath[j] += K.ou_advance(state, b, t, beta[j], var[j], diff[j], masses[j], rs,
                                      ki, wi, fi)
            g2 = 0.0
            for c in range(d):
                gc = state[a, c] - state[b, c]
                g[c] = gc
                g2 += gc * gc
            gn = math.sqrt(g2)
            n_cand[0] += 1
            if gn > gmaj[i]:
                n_exceed[0] += 1
                gmaj[i] = growth * gn
                break
            if K.rng_uniform(rs) * gmaj[i] < gn:
                break
        u1 = K.rng_uniform(rs)
        u2 = K.rng_uniform(rs) if d == 3 else 0.0
        K.impact_vector(g, gn, u1, u2, q)
        mu = masses[i] / (masses[i] + masses[j])
        a0, a1, b0, b1 = K.collide(state, a, b, q, alpha[i, j], mu, 1.0 - mu)
        e_coll[i] += 0.5 * masses[i] * (a1 - a0)
        e_coll[j] += 0.5 * masses[j] * (b1 - b0)
        w4_coll[i] += a1 * a1 - a0 * a0
        w4_coll[j] += b1 * b1 - b0 * b0
        n_coll[pair_of[i, j]] += 1
    return t_end


def rule_collision_time(scene) -> float:
    """tau_c of the fixed-rate rule for ``scene`` (module docstring)."""
    rule = getattr(scene, "collision_rule", None)
    if rule is not None and rule.rule == "fixed_rate":
        return float(rule.collision_time)
    return float(scene.mean_free_time())


def _majorant(system, temps):
    m = system.masses
    s = temps / m
    return MAJORANT_SIGMAS * np.sqrt(s + s.max())


def simulate(system, tau_c, t_end, sample_interval, seed, t_init, progress=False):
    """The homogeneous driver's ``simulate`` with the fixed-rate kernel; same record keys
    (plus ``n_init``, initiations per species)."""
    from kinetic.dataset import COMPONENT_EDGES, SPEED_EDGES

    d = system.dimension
    ns = system.counts.size
    ntot = system.n_total
    n_samples = max(1, int(round(t_end / sample_interval)))
    hist_block = max(1, n_samples // 512)
    n_hb = (n_samples + hist_block - 1) // hist_block
    children = np.random.SeedSequence(seed).spawn(n_samples + 1)
    rng0 = np.random.Generator(np.random.SFC64(children[0]))
    state = np.zeros((ntot, d + 1))
    for i in range(ns):
        o0, o1 = system.offsets[i], system.offsets[i + 1]
        w = rng0.standard_normal((o1 - o0, d)) * math.sqrt(t_init[i] / system.masses[i])
        state[o0:o1, :d] = w - w.mean(axis=0)
    ki, wi, fi = K.ziggurat_tables()
    P = system.npairs.size
    pair_of = np.zeros((ns, ns), dtype=np.int64)
    for p in range(P):
        pair_of[system.pair_i[p], system.pair_j[p]] = p
        pair_of[system.pair_j[p], system.pair_i[p]] = p
    alpha = np.zeros((ns, ns))
    for p in range(P):
        alpha[system.pair_i[p], system.pair_j[p]] = system.alpha_p[p]
        alpha[system.pair_j[p], system.pair_i[p]] = system.alpha_p[p]
    nbin_c, nbin_w = SPEED_EDGES.size - 1, COMPONENT_EDGES.size - 1
    rec = dict(moments=np.zeros((n_samples, ns, 3)), e_coll=np.zeros((n_samples, ns)),
               w4_coll=np.zeros((n_samples, ns)), e_bath=np.zeros((n_samples, ns)),
               n_coll=np.zeros((n_samples, P), dtype=np.int64),
               n_init=np.zeros((n_samples, ns), dtype=np.int64),
               n_cand=np.zeros(P, dtype=np.int64), n_exceed=np.zeros(P, dtype=np.int64),
               speed_counts=np.zeros((n_hb, ns, nbin_c), dtype=np.int64),
               comp_counts=np.zeros((n_hb, ns, nbin_w), dtype=np.int64))
    gmaj = _majorant(system, np.asarray(t_init, dtype=np.float64))
    cand = np.zeros(1, dtype=np.int64)
    shift = np.zeros((ns, d))          # bath-frame moments
    exc = np.zeros(1, dtype=np.int64)
    bar = Bar(t_end, progress, label="dsmc ")
    t, done, interrupted = 0.0, 0, False
    wall0 = _time.perf_counter()
    try:
        for k in range(n_samples):
            rs = K.seed_state(children[k + 1])
            t_target = (k + 1) * sample_interval
            fixed_rate_loop(t, t_target, state, system.offsets, system.masses, system.beta,
                            system.var, system.diff, alpha, pair_of, gmaj, ntot / tau_c, rs,
                            ki, wi, fi, rec["e_coll"][k], rec["w4_coll"][k], rec["e_bath"][k],
                            rec["n_coll"][k], rec["n_init"][k], cand, exc, 1.2)
            t = t_target
            K.synchronize(t, state, system.offsets, system.masses, system.beta, system.var,
                          system.diff, rs, ki, wi, fi, rec["e_bath"][k])
            hb = k // hist_block
            K.sample_moments(state, system.offsets, shift, float(SPEED_EDGES[-1]), nbin_c,
                             float(COMPONENT_EDGES[-1]), nbin_w, rec["moments"][k],
                             rec["speed_counts"][hb], rec["comp_counts"][hb])
            done = k + 1
            temps = system.masses * rec["moments"][k, :, 0] / d
            gmaj = np.maximum(_majorant(system, temps), gmaj)
            bar.update(t, f"T={np.array2string(temps, precision=4)}")
    except KeyboardInterrupt:
        interrupted = True
    bar.update(done * sample_interval, force=True)
    bar.close()
    for key in ("moments", "e_coll", "w4_coll", "e_bath", "n_coll", "n_init"):
        rec[key] = rec[key][:done]
    rec["n_cand"][0] = cand[0]
    rec["n_exceed"][0] = exc[0]
    rec.update(n_done=done, n_planned=n_samples, interrupted=interrupted,
               wall=_time.perf_counter() - wall0, hist_block=hist_block,
               sample_interval=sample_interval, velocities=state[:, :d].copy())
    return rec


def run(scene, particles=None, time=None, seed=None, progress=None, collision_time=None):
    """Homogeneous DSMC of ``scene`` with the fixed-rate rule; the dataset of
    :func:`dsmc_check.homogeneous.run` plus ``initiation_rate`` and ``collision_frequency`` per
    species and the attributes ``collision_rule``, ``fixed_rate_collision_time``.

    collision_time: tau_c of the rule (default :func:`rule_collision_time`).  ``time`` defaults
    to ``[dsmc] time`` or 2000 tau_c.
    """
    from kinetic import dataset as kd

    from .spatial.schema import homogeneous_dataset

    if isinstance(scene, str) or scene is None or hasattr(scene, "__fspath__"):
        from kinetic.scene import load_scene
        scene = load_scene(scene)
    tau_c = float(collision_time) if collision_time is not None else rule_collision_time(scene)
    if not (tau_c > 0 and math.isfinite(tau_c)):
        raise ValueError(f"collision_time = {tau_c}: must be a positive finite number")
    particles, t_total, seed, dt, burn, _ = H._resolve(scene, particles, time, seed)
    if time is None and "time" not in (scene.dsmc or {}):
        t_total = H.DEFAULT_TIME_MFT * tau_c
    if progress is None:
        progress = sys.stderr.isatty()
    system = H.system_from_scene(scene, particles)
    wall0 = _time.perf_counter()
    rec = simulate(system, tau_c, t_total, dt, seed, initial_temperatures(scene), progress)
    wall = _time.perf_counter() - wall0
    ds = homogeneous_dataset(scene, system, rec, dict(particles=particles, time=t_total,
                                                      seed=seed, sample_interval=dt,
                                                      burn_in=burn, tau_c=tau_c), wall)
    k0 = min(rec["n_done"], int(round(ds.attrs["equilibration_time"] / dt)))
    t_used = max(rec["n_done"] - k0, 1) * dt
    init = rec["n_init"][k0:].sum(axis=0) / (system.counts * t_used)
    part = np.zeros(system.counts.size)
    nc = rec["n_coll"][k0:].sum(axis=0)
    for p in range(nc.size):
        part[system.pair_i[p]] += nc[p]
        part[system.pair_j[p]] += nc[p]
    kd.set_var(ds, "initiation_rate", ("species",), init,
               long_name="collisions initiated per particle and unit time (1/tau_c)")
    kd.set_var(ds, "collision_frequency", ("species",), part / (system.counts * t_used),
               long_name="collisions per particle and unit time (both members counted)")
    ds.attrs.update({"collision_rule": "fixed_rate", "fixed_rate_collision_time": tau_c,
                     "algorithm": "continuous-time DSMC, the paper's fixed-rate rule (Poisson "
                                  "initiations at rate N/tau_c, partner among all particles "
                                  "with probability proportional to |g| by rejection), exact "
                                  "Ornstein-Uhlenbeck bath applied lazily per particle"})
    return ds
