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

import json
import math
import sys
import time as _time
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from . import statistics as st

__all__ = ["run", "System", "build_system", "DEFAULT_PARTICLES", "DEFAULT_TIME_MFT",
           "MAJORANT_SIGMAS"]

#: default number of particles (all species together)
DEFAULT_PARTICLES = 50_000
#: default simulated time, in mean free times tau_c at T_b (PHYSICS.md 7)
DEFAULT_TIME_MFT = 2000.0
#: default sampling interval, in mean free times
DEFAULT_SAMPLE_MFT = 2.0
#: majorant g_max,p = MAJORANT_SIGMAS * sqrt(T_i/m_i + T_j/m_j) (or 1.1 x the largest |g| seen
#: in the previous interval, if larger).  For Maxwellians the chance that one candidate exceeds
#: it is exp(-49/2) = 2e-11 (2-D), 1.3e-10 (3-D); exceedances are counted and reported.
MAJORANT_SIGMAS = 7.0
_GMAX_GROWTH = 1.2


def _angular_b1(d: int) -> float:
    """``B_1 = pi^((d-1)/2) / Gamma((d+1)/2)`` (2 in 2-D, pi in 3-D), PHYSICS.md 3."""
    return math.pi ** ((d - 1) / 2) / math.gamma((d + 1) / 2)


@dataclass
class System:
    """Arrays describing the finite particle system (all float64/int64 numpy arrays)."""

    dimension: int
    counts: np.ndarray        # (S,) N_i
    offsets: np.ndarray       # (S+1,)
    masses: np.ndarray        # (S,)
    beta: np.ndarray          # (S,) friction beta_i, 1/time
    var: np.ndarray           # (S,) stationary variance per component D_i/beta_i = T_b/m_i
    diff: np.ndarray          # (S,) D_i, velocity^2/time
    volume: float             # V = N / n
    pair_i: np.ndarray        # (P,) species of the first member of pair type p
    pair_j: np.ndarray        # (P,)
    npairs: np.ndarray        # (P,) number of pairs of type p
    kpair: np.ndarray         # (P,) sigma_ij^(d-1) B_1 / V
    alpha_p: np.ndarray       # (P,) restitution of type p

    @property
    def n_total(self) -> int:
        return int(self.offsets[-1])


def build_system(dimension, masses, diameters, densities, restitution, friction, diffusion,
                 particles: int) -> System:
    """Particle system for plain arrays (scene-independent helper).

    ``friction`` = beta_i, ``diffusion`` = D_i (PHYSICS.md 4).  ``N_i = round(x_i N)``, at least
    2 per species; ``V = N_total / sum n_i``.
    """
    d = int(dimension)
    m = np.asarray(masses, dtype=np.float64)
    s = np.asarray(diameters, dtype=np.float64)
    n = np.asarray(densities, dtype=np.float64)
    a = np.asarray(restitution, dtype=np.float64)
    beta = np.asarray(friction, dtype=np.float64)
    diff = np.asarray(diffusion, dtype=np.float64)
    ns = m.size
    x = n / n.sum()
    counts = np.maximum(2, np.rint(x * particles)).astype(np.int64)
    if counts.max() >= 2 ** 32:
        raise ValueError(f"particles = {particles}: at most 2^32 - 1 per species")
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    volume = float(counts.sum() / n.sum())
    var = np.where(beta > 0, diff / np.where(beta > 0, beta, 1.0), 0.0)
    b1 = _angular_b1(d)
    pi_, pj_, npairs, kp, al = [], [], [], [], []
    for i in range(ns):
        for j in range(i, ns):
            sig = 0.5 * (s[i] + s[j])
            pi_.append(i)
            pj_.append(j)
            npairs.append(counts[i] * (counts[i] - 1) / 2.0 if i == j
                          else float(counts[i] * counts[j]))
            kp.append(sig ** (d - 1) * b1 / volume)
            al.append(a[i, j])
    return System(d, counts, offsets, m, beta, var, diff, volume,
                  np.array(pi_, dtype=np.int64), np.array(pj_, dtype=np.int64),
                  np.array(npairs), np.array(kp), np.array(al))


def system_from_scene(scene, particles: int) -> System:
    """:func:`build_system` for a :class:`kinetic.scene.Scene`."""
    return build_system(scene.dimension, scene.masses, scene.diameters, scene.densities,
                        scene.restitution, scene.friction, scene.diffusion, particles)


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


def simulate(system: System, t_end: float, sample_interval: float, seed: int,
             t_init: np.ndarray, progress: bool = False, hist_block: int | None = None):
    """Run the particle system; returns a dict of raw per-sample records (see :func:`run`).

    ``t_init`` (S,) initial temperatures (Maxwellians, zero total momentum per species).
    Stops cleanly on KeyboardInterrupt (``interrupted`` = True, records up to the last
    completed sampling interval).
    """
    from kinetic.dataset import COMPONENT_EDGES, SPEED_EDGES

    d = system.dimension
    ns = system.counts.size
    ntot = system.n_total
    n_samples = max(1, int(round(t_end / sample_interval)))
    if hist_block is None:
        hist_block = max(1, n_samples // 512)
    n_hblocks = (n_samples + hist_block - 1) // hist_block
    root = np.random.SeedSequence(seed)
    children = root.spawn(n_samples + 1)

    # initial state: Maxwellians at t_init, zero momentum per species
    rng0 = np.random.Generator(np.random.SFC64(children[0]))
    state = np.zeros((ntot, d + 1))
    for i in range(ns):
        o0, o1 = system.offsets[i], system.offsets[i + 1]
        w = rng0.standard_normal((o1 - o0, d)) * math.sqrt(t_init[i] / system.masses[i])
        w -= w.mean(axis=0)
        state[o0:o1, :d] = w
    ki, wi, fi = K.ziggurat_tables()

    nbin_c = SPEED_EDGES.size - 1
    nbin_w = COMPONENT_EDGES.size - 1
    cmax = float(SPEED_EDGES[-1])
    wmax = float(COMPONENT_EDGES[-1])
    moments = np.zeros((n_samples, ns, 3))
    e_coll = np.zeros((n_samples, ns))
    w4_coll = np.zeros((n_samples, ns))
    e_bath = np.zeros((n_samples, ns))
    n_coll = np.zeros((n_samples, system.npairs.size), dtype=np.int64)
    n_cand = np.zeros(system.npairs.size, dtype=np.int64)
    n_exceed = np.zeros(system.npairs.size, dtype=np.int64)
    speed_counts = np.zeros((n_hblocks, ns, nbin_c), dtype=np.int64)
    comp_counts = np.zeros((n_hblocks, ns, nbin_w), dtype=np.int64)
    gmax_seen = np.zeros(system.npairs.size)
    gmax = _gmax(system, np.asarray(t_init, dtype=np.float64), None)
    temps = np.asarray(t_init, dtype=np.float64).copy()

    bar = _Progress(t_end, progress)
    t = 0.0
    done = 0
    interrupted = False
    wall0 = _time.perf_counter()
    try:
        for k in range(n_samples):
            rs = K.seed_state(children[k + 1])
            t_target = (k + 1) * sample_interval
            eb = e_bath[k]
            K.event_loop(t, t_target, state, system.offsets, system.masses, system.beta,
                         system.var, system.diff, system.pair_i, system.pair_j, system.npairs,
                         system.kpair, system.alpha_p, gmax, gmax_seen, rs, ki, wi, fi,
                         e_coll[k], w4_coll[k], eb, n_coll[k], n_cand, n_exceed, _GMAX_GROWTH)
            t = t_target
            K.synchronize(t, state, system.offsets, system.masses, system.beta, system.var,
                          system.diff, rs, ki, wi, fi, eb)
            hb = k // hist_block
            K.sample_moments(state, system.offsets, cmax, nbin_c, wmax, nbin_w,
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
    return dict(n_done=done, n_planned=n_samples, interrupted=interrupted, wall=wall,
                moments=moments[:done], e_coll=e_coll[:done], w4_coll=w4_coll[:done],
                e_bath=e_bath[:done], n_coll=n_coll[:done], n_cand=n_cand, n_exceed=n_exceed,
                speed_counts=speed_counts, comp_counts=comp_counts, hist_block=hist_block,
                sample_interval=sample_interval, velocities=state[:, :d].copy())


def _estimates(system: System, mom, ecoll, w4, ebath, dt):
    """Observables from (batch-)averaged records.

    ``mom`` (..., S, 3) mean ``<|v|^2>, <|v|^4>, <|v|^6>``; ``ecoll``, ``w4``, ``ebath`` (..., S)
    mean per-interval sums (interval length ``dt``).  Returns a dict of arrays (..., S) or (...):
    T_i = m_i <v^2>/d; T_1/T_2; a2, a3 (PHYSICS.md 5); cooling rate zeta_i from
    ``zeta_i T_i = -2 dE_coll,i / (d N_i dt)``; bath power per particle ``dE_bath,i/(N_i dt)``;
    energy_residual (``zeta_i T_i + 2 beta_i T_i - 2 m_i D_i``) / ``(2 m_i D_i)`` and
    fourth_moment_residual of PHYSICS.md 9 relative to ``4 (d+2) D_i <v^2>``.
    """
    d = system.dimension
    m = system.masses
    nn = system.counts.astype(np.float64)
    m2, m4, m6 = mom[..., 0], mom[..., 1], mom[..., 2]
    temp = m * m2 / d
    r4 = d * m4 / ((d + 2) * m2 ** 2)
    r6 = d * d * m6 / ((d + 2) * (d + 4) * m2 ** 3)
    zt = -2.0 * ecoll / (d * nn * dt)
    inj = 2.0 * m * system.diff
    with np.errstate(divide="ignore", invalid="ignore"):
        eres = np.where(inj > 0, (zt + 2.0 * system.beta * temp - inj) / inj, np.nan)
        j4 = w4 / (nn * dt)
        rhs4 = 4.0 * system.beta * m4 - 4.0 * (d + 2) * system.diff * m2
        scale4 = 4.0 * (d + 2) * system.diff * m2
        fres = np.where(scale4 > 0, (j4 - rhs4) / scale4, np.nan)
        ratio = temp[..., 0] / temp[..., 1] if temp.shape[-1] > 1 else np.full(temp.shape[:-1],
                                                                                 np.nan)
    return {"temperature": temp, "temperature_ratio": ratio, "a2": r4 - 1.0,
            "a3": -r6 + 3.0 * r4 - 2.0, "cooling_rate": zt / temp,
            "bath_power": ebath / (nn * dt), "energy_residual": eres,
            "fourth_moment_residual": fres}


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
    dt = min(dt, time)
    return particles, time, seed, dt, burn, tau_c


def run(scene, particles=None, time=None, seed=None, progress=None):
    """Homogeneous DSMC of ``scene``; returns an xarray Dataset in the shared schema.

    particles: total number N (default ``[dsmc] particles`` or :data:`DEFAULT_PARTICLES`);
    time: simulated time in reduced units (default ``[dsmc] time`` or
    :data:`DEFAULT_TIME_MFT` mean free times); seed: integer (default ``[dsmc] seed`` or 0);
    progress: None -> a bar on stderr only when stderr is a TTY.

    Statistics: the first part of the run is discarded (``[dsmc] burn_in``, then MSER-5 on the
    temperature series); standard errors by batch means with batches of about 10 integrated
    autocorrelation times of the slowest of the T_i and T_1/T_2 series.
    """
    from kinetic import dataset as kd

    if isinstance(scene, str) or scene is None or hasattr(scene, "__fspath__"):
        from kinetic.scene import load_scene
        scene = load_scene(scene)
    particles, t_total, seed, dt, burn, tau_c = _resolve(scene, particles, time, seed)
    if progress is None:
        progress = sys.stderr.isatty()
    system = system_from_scene(scene, particles)
    wall0 = _time.perf_counter()
    rec = simulate(system, t_total, dt, seed, _initial_temperatures(scene), progress=progress)
    wall = _time.perf_counter() - wall0
    return _dataset(scene, system, rec, dict(particles=particles, time=t_total, seed=seed,
                                             sample_interval=dt, burn_in=burn, tau_c=tau_c),
                    wall, kd)


def _dataset(scene, system, rec, cfg, wall, kd):
    d = system.dimension
    ns = system.counts.size
    dt = cfg["sample_interval"]
    m_done = rec["n_done"]
    mom = rec["moments"]
    temp_t = system.masses * mom[:, :, 0] / d if m_done else np.zeros((0, ns))
    tgrid = dt * np.arange(1, m_done + 1)
    msgs = []
    status = kd.STATUS_OK

    # --- equilibration: fixed burn-in, then MSER-5 on every T_i and T_1/T_2 ---
    k_burn = min(m_done, int(math.ceil(cfg["burn_in"] / dt - 1e-9)))
    series = [temp_t[k_burn:, i] for i in range(ns)]
    if ns > 1:
        series.append(temp_t[k_burn:, 0] / temp_t[k_burn:, 1])
    k_mser, equilibrated = 0, m_done - k_burn >= 2
    for s_ in series:
        kk, ok = st.mser_truncation(s_)
        k_mser = max(k_mser, kk)
        equilibrated = equilibrated and ok
    k0 = k_burn + k_mser
    used = m_done - k0
    if not equilibrated:
        status = kd.STATUS_NOT_CONVERGED
        msgs.append("equilibration not detected (MSER-5 truncation at the end of its search "
                    "range): run longer")
    if scene.bath.recipe == "none" and np.any(system.alpha_p < 1):
        msgs.append("no bath: freely cooling state, temperatures decay in time; ratios and "
                    "Sonine coefficients refer to the homogeneous cooling state")

    # --- batch means ---
    taus = [st.integrated_autocorrelation_time(s_[k_mser:]) for s_ in series] if used >= 4 else []
    tau = float(np.nanmax(taus)) if taus and np.any(np.isfinite(taus)) else math.nan
    b, nb, adequate = st.choose_batches(used, tau)
    if used >= 2 and not adequate:
        status = kd.STATUS_NOT_CONVERGED
        msgs.append(f"only {used} samples after equilibration for tau_int = {tau:.3g}: batches "
                    f"shorter than 4 tau_int, error bars may be too small; run longer")
    if used >= 1:
        sl = slice(k0, m_done)
        est = _estimates(system, mom[sl].mean(axis=0), rec["e_coll"][sl].mean(axis=0),
                         rec["w4_coll"][sl].mean(axis=0), rec["e_bath"][sl].mean(axis=0), dt)
    else:
        est = _estimates(system, np.full((ns, 3), np.nan), np.full(ns, np.nan),
                         np.full(ns, np.nan), np.full(ns, np.nan), dt)
    if used >= 2 and nb >= 2:
        bm = st.batch_values(mom[k0:], b, nb)
        bv = _estimates(system, bm, st.batch_values(rec["e_coll"][k0:], b, nb),
                        st.batch_values(rec["w4_coll"][k0:], b, nb),
                        st.batch_values(rec["e_bath"][k0:], b, nb), dt)
        err = {k: np.std(v, axis=0, ddof=1) / math.sqrt(nb) for k, v in bv.items()}
    else:
        err = {k: np.full(np.shape(v), np.nan) for k, v in est.items()}
    if rec["interrupted"]:
        status = kd.STATUS_NOT_CONVERGED
        msgs.insert(0, f"interrupted at t = {m_done * dt:.6g} of {cfg['time']:.6g}; "
                       f"statistics from the samples taken")
    if used < 2:
        status = kd.STATUS_FAILED if m_done == 0 else kd.STATUS_NOT_CONVERGED
        msgs.append("fewer than 2 samples after equilibration: no statistics")

    ds = kd.new_dataset(scene, "dsmc")
    kd.add_reduced_speed_coords(ds)
    ds.coords["t"] = ("t", tgrid)
    ds["t"].attrs = dict(kd.VARIABLES["t"])
    sp = ("species",)
    for name in ("temperature", "a2", "a3", "cooling_rate", "energy_residual",
                 "fourth_moment_residual"):
        kd.set_var(ds, name, sp, est[name])
        kd.set_var(ds, name + "_stderr", sp, err[name])
    kd.set_var(ds, "bath_power", sp, est["bath_power"],
               long_name="energy injected by the bath per particle and unit time", units="1",
               reference="T_b per reduced time unit")
    kd.set_var(ds, "bath_power_stderr", sp, err["bath_power"],
               long_name="standard error of the energy injected by the bath per particle",
               units="1")
    kd.set_var(ds, "temperature_ratio", (), est["temperature_ratio"])
    kd.set_var(ds, "temperature_ratio_stderr", (), err["temperature_ratio"])
    kd.set_var(ds, "temperature_t", ("t", "species"), temp_t)

    # histograms over the used samples (histogram blocks wholly after the truncation point)
    hblk = rec["hist_block"]
    hb0 = int(math.ceil(k0 / hblk))
    hb1 = int(math.ceil(m_done / hblk))
    sc = rec["speed_counts"][hb0:hb1].sum(axis=0)
    cc = rec["comp_counts"][hb0:hb1].sum(axis=0)
    n_hist_samples = max(0, m_done - hb0 * hblk)
    tot = system.counts.astype(np.float64)[:, None] * n_hist_samples
    dc = np.diff(kd.SPEED_EDGES)[None, :]
    dw = np.diff(kd.COMPONENT_EDGES)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        kd.set_var(ds, "speed_counts", ("species", "c_bin"), sc)
        kd.set_var(ds, "speed_pdf", ("species", "c_bin"), sc / (tot * dc),
                   normalisation="counts / (N_i samples bin_width); all speeds counted in N_i")
        kd.set_var(ds, "component_counts", ("species", "w_bin"), cc)
        kd.set_var(ds, "component_pdf", ("species", "w_bin"), cc / (tot * d * dw),
                   normalisation="counts / (d N_i samples bin_width), pooled over components")
    ncoll_used = rec["n_coll"][k0:].sum() if used > 0 else 0
    ncoll_all = int(rec["n_coll"].sum())
    kd.set_var(ds, "collisions", (), ncoll_all, long_name="accepted (inelastic) collisions")
    kd.set_var(ds, "wall_time", (), wall)
    kd.set_status(ds, status, "; ".join(msgs))
    ds.attrs.update({
        "seed": int(cfg["seed"]), "particles": int(system.n_total),
        "particles_per_species": json.dumps([int(c) for c in system.counts]),
        "time": float(cfg["time"]), "time_simulated": float(m_done * dt),
        "sample_interval": float(dt), "mean_free_time": float(cfg["tau_c"]),
        "volume": float(system.volume), "burn_in": float(cfg["burn_in"]),
        "equilibration_time": float(k0 * dt), "equilibrated": int(bool(equilibrated)),
        "samples": int(m_done), "samples_used": int(used),
        "autocorrelation_time": float(tau * dt) if np.isfinite(tau) else -1.0,
        "autocorrelation_time_samples": float(tau) if np.isfinite(tau) else -1.0,
        "batch_length": int(b), "batches": int(nb),
        "collisions": ncoll_all, "collisions_used": int(ncoll_used),
        "candidates": int(rec["n_cand"].sum()),
        "majorant_exceedances": int(rec["n_exceed"].sum()),
        "collisions_per_second": float(ncoll_all / rec["wall"]) if rec["wall"] > 0 else 0.0,
        "interrupted": int(rec["interrupted"]),
        "rng": "xoshiro256** state per sampling interval seeded from SeedSequence(seed).spawn; "
                "ziggurat normals; initial state numpy SFC64",
        "algorithm": "continuous-time DSMC (Poisson thinning at a majorant rate per species pair,"
                     " exact Ornstein-Uhlenbeck bath propagator applied lazily per particle)",
        "stderr_method": "batch means, batch length about 10 integrated autocorrelation times",
    })
    return ds
