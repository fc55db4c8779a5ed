"""Homogeneous DSMC driver: continuous-time particle simulation of a driven granular mixture.

``run(scene)`` simulates the spatially homogeneous Kac/Boltzmann dynamics of docs/physics.md:
smooth inelastic hard disks/spheres (corrected collision rule, section 2) in a heat bath
(Ornstein-Uhlenbeck recipes 1, 2, white noise, or none; section 4), and returns the shared
dataset schema (the dataset schema of kinetic.dataset, method "dsmc").

Model of the finite system (reduced units of the scene):
* ``N_i = round(x_i N)`` particles of species i (at least 2), velocities only (homogeneous);
  simulated volume ``V = N / n`` (n the total number density), so pair (a in i, b in j)
  collides at rate ``sigma_ij^(d-1) B_1 |v_a - v_b| / V`` and there are ``N_i N_j``
  (``N_i (N_i - 1)/2`` for i = j) pairs: the Kac master equation whose N -> infinity limit is
  the Boltzmann equation of docs/physics.md#collision-integral.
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

from .defaults import DEFAULT_PARTICLES, DEFAULT_SAMPLE_MFT, DEFAULT_TIME_MFT
from .sampling import MAJORANT_SIGMAS, initial_temperatures, simulate
from .system import (System, build_system, particle_counts, scene_forces,  # noqa: F401
                     system_from_scene)


__all__ = ["run", "System", "build_system", "simulate", "resource_estimate",
           "DEFAULT_PARTICLES", "DEFAULT_TIME_MFT", "MAJORANT_SIGMAS"]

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
    histograms and the dataset's copies; times the replicas.  Time: candidates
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
    of the N-particle system run in parallel threads, one per core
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
    t_init = initial_temperatures(scene)
    recs = rp.run_replicas(system, t_total, dt, seed, t_init, replicas, progress)
    if on_sampled is not None:
        on_sampled()
    wall = _time.perf_counter() - wall0
    return analysis.dataset(scene, system, recs, dict(particles=particles, time=t_total,
                                                      seed=seed, sample_interval=dt,
                                                      burn_in=burn, tau_c=tau_c), wall, kd)
