"""Homogeneous DSMC driver: continuous-time particle simulation of a driven granular mixture.

``run(scene)`` simulates the spatially homogeneous Kac/Boltzmann dynamics of PHYSICS.md:
smooth inelastic hard disks/spheres (corrected collision rule, section 2) in a heat bath
(Ornstein-Uhlenbeck recipes 1, 2, white noise, or none; section 4), and returns the shared
dataset schema (CONTRACT.md, method "dsmc").

Model of the finite system (reduced units of the scene):
* ``N_i = round(x_i N)`` particles of species i (at least 2), velocities only (homogeneous);
  simulated volume ``V = N / n`` (n the total number density), so pair (a in i, b in j)
  collides at rate ``sigma_ij^(d-1) B_1 |v_a - v_b| / V`` and there are ``N_i N_j``
  (``N_i (N_i - 1)/2`` for i = j) pairs: the Kac master equation whose N -> infinity limit is
  the Boltzmann equation of PHYSICS.md section 3.
* No time step: collisions by Poisson thinning at a majorant rate (kernels.event_loop), the
  bath by its exact propagator, applied lazily per particle.
* Every ``sample_interval`` all particles are advanced to the sampling time and the moments
  ``<|v|^2>, <|v|^4>, <|v|^6>`` per species and the histograms are recorded; energy changes by
  collisions and by the bath are accumulated per interval.

Random numbers: ``numpy.random.SeedSequence(seed).spawn(M + 1)``: the first child seeds the
initial velocities (numpy ``Generator(SFC64)``), child ``k + 1`` seeds the explicit xoshiro256**
state passed to the kernels for sampling interval k (kernels.py), so a run is reproducible bit
for bit for a seed and independent of the thread count (the kernels are serial).
"""
from __future__ import annotations

import math
import sys
import time as _time

import numpy as np

from . import kernels as K
from .defaults import DEFAULT_PARTICLES, DEFAULT_SAMPLE_MFT, DEFAULT_TIME_MFT
from .system import (System, build_system, particle_counts, scene_forces,  # noqa: F401
                     system_from_scene)


__all__ = ["run", "System", "build_system", "simulate", "resource_estimate",
           "DEFAULT_PARTICLES", "DEFAULT_TIME_MFT", "MAJORANT_SIGMAS"]

#: majorant g_max,p = MAJORANT_SIGMAS * sqrt(T_i/m_i + T_j/m_j) (or 1.1 x the largest |g| seen
#: in the previous interval, if larger).  For Maxwellians the chance that one candidate exceeds
#: it would be exp(-49/2) = 2e-11 (2-D); measured with a bath about 1.5e-9 (5 in 3.3e9: the
#: tails are overpopulated).  No bath: the bound is exact (kernels.event_loop); with a bath an
#: exceeding candidate is accepted and its bound raised, and the count is in the message.
MAJORANT_SIGMAS = 7.0
_GMAX_GROWTH = 1.2


def _initial_temperatures(scene) -> np.ndarray:
    """Start from the Maxwellian closure's temperatures (close to the steady state) if the
    closure is available and converges, else from ``T_b``."""
    tb = np.full(scene.n_species, scene.bath_temperature)
    if scene.bath.recipe == "none":
        return tb
    try:
        from kinetic.closure import closure_temperatures
        res = closure_temperatures(scene)
        t = np.asarray(res.temperature, dtype=np.float64)
        if t.shape == tb.shape and np.all(np.isfinite(t)) and np.all(t > 0):
            return t
    except Exception:  # closure missing or failed: T_b is a valid (slower) start
        pass
    return tb


def _gmax(system: System, temps: np.ndarray, seen: np.ndarray | None) -> np.ndarray:
    """Majorant relative speeds per pair type (see :data:`MAJORANT_SIGMAS`)."""
    m = system.masses
    s = np.sqrt(temps[system.pair_i] / m[system.pair_i] + temps[system.pair_j] / m[system.pair_j])
    g = MAJORANT_SIGMAS * s
    if seen is not None:
        g = np.maximum(g, 1.1 * seen)
    return g


class _Progress:
    """Minimal stderr progress bar (no dependency), redrawn at most every 0.5 s."""

    def __init__(self, total: float, enabled: bool):
        self.total = total
        self.enabled = enabled
        self.t0 = _time.perf_counter()
        self.last = 0.0

    def update(self, done: float, extra: str = "", force: bool = False):
        if not self.enabled:
            return
        now = _time.perf_counter()
        if not force and now - self.last < 0.5:
            return
        self.last = now
        frac = min(1.0, done / self.total) if self.total > 0 else 1.0
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\rdsmc [{bar:<30}] {100 * frac:5.1f}%  {el:6.1f}s  eta {eta:6.1f}s "
                         f"{extra}")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _initial_state(system: System, t_init, rng0) -> np.ndarray:
    """Maxwellians at ``t_init`` (per-axis ``T_k / T_b`` scaled and drifting at ``F/(m beta)``
    with a general bath), each species' mean set exactly (zero, or the drift)."""
    d = system.dimension
    state = np.zeros((system.n_total, d + 1))
    for i in range(system.counts.size):
        o0, o1 = system.offsets[i], system.offsets[i + 1]
        w = rng0.standard_normal((o1 - o0, d)) * math.sqrt(t_init[i] / system.masses[i])
        w -= w.mean(axis=0)
        if system.general:
            w *= np.sqrt(system.axis_temperatures / system.axis_temperatures.mean())
            w += system.drift[i]
        state[o0:o1, :d] = w
    return state


def remove_centre_of_mass(state, system: System, e_bath) -> np.ndarray:
    """Subtract the centre-of-mass velocity ``U = sum m v / sum m`` from every particle (white
    noise); the kinetic energy this removes, ``-m_i (U . P_i) + N_i m_i U^2 / 2`` per species,
    is booked in ``e_bath``.  Returns U.

    Why this is the homogeneous kinetic equation's dynamics: white noise kicks each particle
    independently, so the total momentum random-walks (variance ``2 D t`` per unit mass and
    particle, nothing damps it) while the kinetic equation has zero mean velocity.  Collisions
    depend only on relative velocities and the noise is additive, so a common shift of all
    velocities commutes with the dynamics (Galilean invariance): removing U at the sampling
    times leaves every relative velocity, hence every collision, unchanged, and puts the
    snapshot in the centre-of-mass frame, where the total momentum is zero as in the kinetic
    equation.  (Without it T_i is biased by ``m_i 2 D t / N``, growing with the run time.)
    """
    d = system.dimension
    m = system.masses
    p_sp = np.array([state[system.offsets[i]:system.offsets[i + 1], :d].sum(axis=0)
                     for i in range(m.size)]) * m[:, None]
    mtot = float(np.sum(m * system.counts))
    u = p_sp.sum(axis=0) / mtot
    state[:, :d] -= u
    e_bath += -(p_sp @ u) + 0.5 * m * system.counts * float(u @ u)
    return u


def _species_means(state, system: System) -> np.ndarray:
    d = system.dimension
    return np.array([state[system.offsets[i]:system.offsets[i + 1], :d].mean(axis=0)
                     for i in range(system.counts.size)])


def histogram_edges():
    """``(SPEED_EDGES, COMPONENT_EDGES)`` of the shared schema (kinetic.dataset)."""
    from kinetic.dataset import COMPONENT_EDGES, SPEED_EDGES
    return SPEED_EDGES, COMPONENT_EDGES


def simulate(system: System, t_end: float, sample_interval: float, seed,
             t_init: np.ndarray, progress: bool = False, hist_block: int | None = None,
             edges=None):
    """Run the particle system; returns a dict of raw per-sample records (see :func:`run`).

    ``seed``: an integer or a ``numpy.random.SeedSequence`` (replicas pass their own child).
    ``t_init`` (S,) initial temperatures (Maxwellians, zero total momentum per species).
    Moments are bath-frame moments, except with white noise (centre of mass removed at each
    sampling time, :func:`remove_centre_of_mass`, and moments about each species' mean
    velocity) and with a general bath (moments about each species' mean velocity; the mean
    velocities and per-axis variances are recorded in ``drift_t``, ``axis_t``).
    ``edges``: the histogram edges (default :func:`histogram_edges`; a replica process gets
    them from its parent and need not import the dataset module).
    Stops cleanly on KeyboardInterrupt (``interrupted`` = True, records up to the last
    completed sampling interval).
    """
    SPEED_EDGES, COMPONENT_EDGES = histogram_edges() if edges is None else edges

    d = system.dimension
    ns = system.counts.size
    n_samples = max(1, int(round(t_end / sample_interval)))
    if hist_block is None:
        hist_block = max(1, n_samples // 512)
    n_hblocks = (n_samples + hist_block - 1) // hist_block
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    children = root.spawn(n_samples + 1)

    state = _initial_state(system, t_init, np.random.Generator(np.random.SFC64(children[0])))
    ki, wi, fi = K.ziggurat_tables()
    general = system.general
    sqvar = system.sqvar if general else np.zeros((ns, d))
    drift = system.drift if general else np.zeros((ns, d))
    peculiar = general or system.white_noise
    shift = np.zeros((ns, d))

    nbin_c = SPEED_EDGES.size - 1
    nbin_w = COMPONENT_EDGES.size - 1
    cmax = float(SPEED_EDGES[-1])
    wmax = float(COMPONENT_EDGES[-1])
    moments = np.zeros((n_samples, ns, 3))
    drift_t = np.zeros((n_samples, ns, d)) if peculiar else None
    axis_t = np.zeros((n_samples, ns, d)) if general else None
    e_coll = np.zeros((n_samples, ns))
    w4_coll = np.zeros((n_samples, ns))
    e_bath = np.zeros((n_samples, ns))
    n_coll = np.zeros((n_samples, system.npairs.size), dtype=np.int64)
    n_cand = np.zeros(system.npairs.size, dtype=np.int64)
    n_exceed = np.zeros(system.npairs.size, dtype=np.int64)
    n_raise = np.zeros(system.npairs.size, dtype=np.int64)
    speed_counts = np.zeros((n_hblocks, ns, nbin_c), dtype=np.int64)
    comp_counts = np.zeros((n_hblocks, ns, nbin_w), dtype=np.int64)
    gmax_seen = np.zeros(system.npairs.size)
    gmax = _gmax(system, np.asarray(t_init, dtype=np.float64), None)
    gmax_max = gmax.copy()
    temps = np.asarray(t_init, dtype=np.float64).copy()

    bar = _Progress(t_end, progress)
    t = 0.0
    done = 0
    interrupted = False
    wall0 = _time.perf_counter()
    cpu0 = _time.thread_time()
    try:
        for k in range(n_samples):
            rs = K.seed_state(children[k + 1])
            t_target = (k + 1) * sample_interval
            eb = e_bath[k]
            K.event_loop(t, t_target, state, system.offsets, system.masses, system.beta,
                         system.var, system.diff, sqvar, drift, general, system.pair_i,
                         system.pair_j, system.npairs, system.kpair, system.alpha_p, gmax,
                         gmax_seen, rs, ki, wi, fi, e_coll[k], w4_coll[k], eb, n_coll[k],
                         n_cand, n_exceed, n_raise, _GMAX_GROWTH)
            np.maximum(gmax_max, gmax, out=gmax_max)
            t = t_target
            if general:
                K.synchronize_general(t, state, system.offsets, system.masses, system.beta,
                                      sqvar, drift, rs, ki, wi, fi, eb)
            else:
                K.synchronize(t, state, system.offsets, system.masses, system.beta, system.var,
                              system.diff, rs, ki, wi, fi, eb)
            if system.white_noise:
                remove_centre_of_mass(state, system, eb)
            if peculiar:
                shift = _species_means(state, system)
                drift_t[k] = shift
            if general:
                for i in range(ns):
                    w = state[system.offsets[i]:system.offsets[i + 1], :d] - shift[i]
                    axis_t[k, i] = np.mean(w * w, axis=0)
            hb = k // hist_block
            K.sample_moments(state, system.offsets, shift, cmax, nbin_c, wmax, nbin_w,
                             moments[k], speed_counts[hb], comp_counts[hb])
            done = k + 1
            temps = system.masses * moments[k, :, 0] / d
            gmax = _gmax(system, temps, gmax_seen)
            gmax_seen[:] = 0.0
            bar.update(t, f"T={np.array2string(temps, precision=4)}")
    except KeyboardInterrupt:
        interrupted = True
    bar.update(done * sample_interval, force=True)
    bar.close()
    wall = _time.perf_counter() - wall0
    cpu = _time.thread_time() - cpu0
    return dict(n_done=done, n_planned=n_samples, interrupted=interrupted, wall=wall, cpu=cpu,
                moments=moments[:done], e_coll=e_coll[:done], w4_coll=w4_coll[:done],
                e_bath=e_bath[:done], n_coll=n_coll[:done], n_cand=n_cand, n_exceed=n_exceed,
                n_raise=n_raise, gmax_max=gmax_max,
                drift_t=None if drift_t is None else drift_t[:done],
                axis_t=None if axis_t is None else axis_t[:done],
                speed_counts=speed_counts, comp_counts=comp_counts, hist_block=hist_block,
                sample_interval=sample_interval, velocities=state[:, :d].copy())


def _resolve(scene, particles, time, seed):
    cfg = dict(scene.dsmc) if getattr(scene, "dsmc", None) else {}
    tau_c = scene.mean_free_time()
    particles = int(particles if particles is not None else cfg.get("particles",
                                                                      DEFAULT_PARTICLES))
    time = float(time if time is not None else cfg.get("time", DEFAULT_TIME_MFT * tau_c))
    seed = int(seed if seed is not None else cfg.get("seed", 0))
    dt = float(cfg.get("sample_interval", DEFAULT_SAMPLE_MFT * tau_c))
    burn = float(cfg.get("burn_in", 0.0))
    if particles < 2:
        raise ValueError(f"particles = {particles}: need at least 2")
    if not (time > 0 and math.isfinite(time)):
        raise ValueError(f"time = {time}: must be a positive finite number")
    if seed < 0:
        raise ValueError(f"seed = {seed}: must be a non-negative integer")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dsmc.sample_interval = {dt}: must be a positive finite number")
    if not (burn >= 0 and math.isfinite(burn)):
        raise ValueError(f"dsmc.burn_in = {burn}: must be a non-negative finite number")
    dt = min(dt, time)
    if burn >= time or (burn > 0 and burn > time - 2 * dt):
        raise ValueError(f"dsmc.burn_in = {burn:g}: leaves fewer than 2 samples of the run "
                         f"(time = {time:g}, sample_interval = {dt:g}); need burn_in < "
                         f"{max(time - 2 * dt, 0.0):g} or a longer time")
    return particles, time, seed, dt, burn, tau_c


#: measured cost (2-core development machine, with margin): seconds per collision candidate
#: and per particle per sampling interval (bath sweep, moments, histograms)
_SECONDS_PER_CANDIDATE = 4e-7
_SECONDS_PER_PARTICLE_SAMPLE = 4e-8


def resource_estimate(scene, particles: int, time: float, sample_interval: float,
                      replicas: int = 1) -> tuple[float, float]:
    """``(bytes, seconds)`` a run will need, from the sizes alone (before any allocation).

    Memory: the state (``N (d+1)`` float64) and a scratch copy, per-sample records
    (``~(7 S + P)`` float64 and one ``SeedSequence`` child of about 700 bytes per sample), the
    histograms and the dataset's copies; times the replicas (processes).  Time: candidates
    ``~ 1.6 N t / tau_c`` (the majorant rate at the start; fewer once cooled) at
    :data:`_SECONDS_PER_CANDIDATE` plus a sweep over the particles per sample, per core.
    """
    d = scene.dimension
    ns = scene.n_species
    npt = ns * (ns + 1) // 2
    n_samples = max(1.0, time / sample_interval)
    per_sample = 8.0 * (7 * ns + npt + 2 * ns * d) + 700.0
    hist = 512 * ns * 400 * 8.0
    nbytes = replicas * (2 * particles * (d + 1) * 8.0 + n_samples * per_sample * 2 + hist)
    tau_c = scene.mean_free_time()
    cand = 1.6 * particles * time / tau_c
    seconds = cand * _SECONDS_PER_CANDIDATE + n_samples * particles * _SECONDS_PER_PARTICLE_SAMPLE
    return nbytes, seconds


def run(scene, particles=None, time=None, seed=None, progress=None, replicas: int = 1,
        allow_large: bool = False, on_sampled=None):
    """Homogeneous DSMC of ``scene``; returns an xarray Dataset in the shared schema.

    particles: total number N (default ``[dsmc] particles`` or :data:`DEFAULT_PARTICLES`);
    time: simulated time in reduced units (default ``[dsmc] time`` or
    :data:`DEFAULT_TIME_MFT` mean free times); seed: integer (default ``[dsmc] seed`` or 0);
    progress: None -> a bar on stderr only when stderr is a TTY; replicas: independent copies
    of the N-particle system run in parallel processes, one per core
    (:mod:`dsmc_check.replicas`), combined into one estimate; allow_large: skip the up-front
    memory and time limits (:mod:`kinetic.limits`); on_sampled: called without arguments when
    the sampling has ended (the command line then shields the analysis and the write from a
    further Ctrl-C).

    Statistics (:mod:`dsmc_check.analysis`): the first part of the run is discarded
    (``[dsmc] burn_in``, then MSER-5 on the monitored series); standard errors by batch means
    with batches of about 10 integrated autocorrelation times of the slowest series.
    Refused before any work (ValueError): a species with fewer than 2 particles, a burn-in
    that leaves fewer than 2 samples, a run beyond the memory or time limits.
    """
    from kinetic import dataset as kd
    from kinetic import limits

    from . import analysis, replicas as rp

    if isinstance(scene, str) or scene is None or hasattr(scene, "__fspath__"):
        from kinetic.scene import load_scene
        scene = load_scene(scene)
    particles, t_total, seed, dt, burn, tau_c = _resolve(scene, particles, time, seed)
    replicas = rp.check_replicas(replicas)
    nbytes, seconds = resource_estimate(scene, particles, t_total, dt, replicas)
    limits.check(nbytes, seconds, f"a DSMC of {particles:g} particles for time {t_total:g} "
                 f"({t_total / dt:.3g} samples)", allow=allow_large)
    if progress is None:
        progress = sys.stderr.isatty()
    system = system_from_scene(scene, particles)
    wall0 = _time.perf_counter()
    t_init = _initial_temperatures(scene)
    recs = rp.run_replicas(system, t_total, dt, seed, t_init, replicas, progress)
    if on_sampled is not None:
        on_sampled()
    wall = _time.perf_counter() - wall0
    return analysis.dataset(scene, system, recs, dict(particles=particles, time=t_total,
                                                      seed=seed, sample_interval=dt,
                                                      burn_in=burn, tau_c=tau_c), wall, kd)
