"""Self-diffusion from the velocity autocorrelation of the homogeneous DSMC, and the Einstein ratio.

Green-Kubo (docs/physics.md#anisotropy): in a force-free steady state with a friction bath,

    D_i^self = (1/d) int_0^inf <v(0) . v(t)>_i dt,

the average over the particles of species i and over time origins. A tagged particle's velocity
decorrelates by the bath friction beta_i and by its collisions, so the integral is cut at a lag
``max_lag`` of several ``1/(beta_i + collision rate)``; the VACF value there is reported
(``tail``) so that the cut can be judged. Units: length^2 / time of the scene's reduced units.

Sampling: the event-driven kernels of :mod:`dsmc_check.kernels` run between the points of a
regular time grid of step ``lag_step``; at each point every particle is advanced to that time by
the exact bath propagator (``kernels.synchronize``) and its velocity fed to a streaming
estimator (no history is stored beyond ``max_lag``):

    x_k = (dt / d) mean_{p in i} v_p(t_k) . sum_{l=0}^{L} w_l v_p(t_{k+l}),   D_i = mean_k x_k,

trapezoidal weights w (``w_0 = w_L = 1/2``), ``L = max_lag / dt``; the window sum is carried
from one origin to the next, so the cost per sample is O(N d). The error of D_i is the
batch-means error of the series x_k (:mod:`dsmc_check.statistics`: integrated autocorrelation
time, :func:`~dsmc_check.statistics.batch_plan`), the way the DSMC dataset's errors are made.
The VACF curve itself is accumulated from origins every ``L/8`` samples (for plots and as a
check of the integral). Velocities are taken in the centre-of-mass frame (the finite system's
slowly decaying total momentum would add ``1/(N <m> beta)`` to D; :func:`simulate_vacf`).

Einstein ratio ``E_i = mu_i T_i / D_i^self`` with the mobility of a *tagged* particle of species i,
not the mobility under a force on the whole species (``kinetic.anisotropic``'s ``mobility`` of a
forced species): collisions within species i conserve its momentum, so a force on all of it is
resisted only by the bath and the other species (a mobility about 10 times the tagged one in
``paper_default``), and a few pulled copies at low concentration drag the whole gas along
(momentum leaves only through the weak bath; 3 % of the heavy tagged mobility at concentration
1e-3 in ``paper_default``). :func:`pulled_halves_scene` splits every species into two identical
halves pulled by +F and -F: the gas as a whole is not dragged (symmetry), and in linear
response a half's drift is ``F`` times the tagged-particle mobility (the cross-correlations of
distinct particles of one species enter with opposite signs from the two halves and cancel, up
to one pair in N_i/2). :func:`tagged_mobility` reads it from a grid or DSMC dataset of that
scene. In an elastic gas with a bath ``E_i = 1`` (fluctuation-dissipation).
The regular driver (:mod:`dsmc_check.homogeneous`) is not touched: this module runs its own loop
over the same kernels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from . import statistics as st
from .sampling import _GMAX_GROWTH, _gmax, _initial_state, initial_temperatures
from .system import System, system_from_scene

__all__ = ["VacfAccumulator", "simulate_vacf", "analyse", "run", "Diffusion", "einstein_ratio",
           "pulled_halves_scene", "tagged_mobility", "einstein_row", "MAX_BUFFER_BYTES"]

#: largest history buffer ``(L + 1) x rows x d`` float64 allowed (bytes)
MAX_BUFFER_BYTES = 4e8


class VacfAccumulator:
    """Streaming Green-Kubo estimator over groups of rows (species) of a velocity snapshot.

    ``offsets`` (G+1,): rows ``offsets[g]:offsets[g+1]`` form group g; ``lags`` L; ``dt`` the
    sample step; ``dim`` d. :meth:`add` takes the snapshot (rows, d) at the next grid time."""

    def __init__(self, offsets, lags: int, dt: float, dim: int, curve_origins: int = 8):
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.L = int(lags)
        self.dt = float(dt)
        self.d = int(dim)
        rows = int(self.offsets[-1])
        self.ring = np.zeros((self.L + 1, rows, self.d))
        self.window = np.zeros((rows, self.d))
        self.sizes = np.diff(self.offsets).astype(np.float64)
        self.stride = max(1, (self.L + 1) // curve_origins)
        g = self.offsets.size - 1
        self.curve = np.zeros((g, self.L + 1))
        self.curve_count = np.zeros(self.L + 1)
        self.x = []
        self.j = 0

    def _group_mean(self, per_row):
        return np.add.reduceat(per_row, self.offsets[:-1]) / self.sizes

    def add(self, v) -> None:
        L, j = self.L, self.j
        self.window += v
        self.ring[j % (L + 1)] = v
        # the VACF curve: origins k = j - l on the stride grid, 0 <= l <= L
        k0 = max(0, j - L)
        first = k0 + (-k0) % self.stride
        for k in range(first, j + 1, self.stride):
            lag = j - k
            self.curve[:, lag] += self._group_mean(np.einsum("rd,rd->r",
                                                             self.ring[k % (L + 1)], v))
            self.curve_count[lag] += 1
        if j >= L:
            vk = self.ring[(j - L) % (L + 1)]
            y = self.window - 0.5 * (vk + v)
            self.x.append(self._group_mean(np.einsum("rd,rd->r", vk, y)) * self.dt / self.d)
            self.window -= vk
        self.j = j + 1

    def series(self) -> np.ndarray:
        """(origins, G) per-origin estimates x_k."""
        return np.array(self.x).reshape(-1, self.offsets.size - 1)

    def vacf(self) -> np.ndarray:
        """(G, L+1) mean ``<v(0) . v(t_l)>`` per group (NaN where no origin reached the lag)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.curve / self.curve_count[None, :]


def _check(system: System, lag_step, max_lag, t_record, burn_in):
    if system.general:
        raise ValueError("diffusion: needs a force-free scene with an isotropic bath "
                         "(forces or per-axis bath temperatures given); the Green-Kubo "
                         "integral is taken in the force-free steady state")
    if not np.all(system.beta > 0):
        raise ValueError("diffusion: needs a bath with friction (recipe 1 or 2) for every "
                         "species: without it there is no force-free steady state")
    for name, v in (("lag_step", lag_step), ("max_lag", max_lag), ("time", t_record)):
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"diffusion: {name} = {v}: must be a positive finite number")
    if not (burn_in >= 0 and math.isfinite(burn_in)):
        raise ValueError(f"diffusion: burn_in = {burn_in}: must be a non-negative finite number")
    L = int(round(max_lag / lag_step))
    if L < 2:
        raise ValueError(f"diffusion: max_lag = {max_lag:g} is less than 2 lag steps "
                         f"({lag_step:g})")
    n = int(round(t_record / lag_step))
    if n < 10 * L:
        raise ValueError(f"diffusion: time = {t_record:g} gives {n} samples, fewer than 10 "
                         f"windows of max_lag ({L} samples): need time >= {10 * max_lag:g}")
    rows = system.n_total + system.counts.size
    nbytes = (L + 1) * rows * system.dimension * 8.0
    if nbytes > MAX_BUFFER_BYTES:
        raise ValueError(f"diffusion: the history buffer needs {nbytes / 1e6:.0f} MB "
                         f"(> {MAX_BUFFER_BYTES / 1e6:.0f} MB): use fewer particles or a "
                         "larger lag_step")
    return L, n


def simulate_vacf(system: System, t_record: float, lag_step: float, max_lag: float, seed=0,
                  t_init=None, burn_in: float = 0.0, frame: str = "centre_of_mass") -> dict:
    """Run the particle system, discard ``burn_in``, then sample every ``lag_step`` for
    ``t_record`` and feed the streaming estimator (every particle). Returns a dict of raw
    records (:func:`analyse` makes the estimates).

    ``frame``: "centre_of_mass" (default) correlates ``v_p - P/M`` (P the total momentum, M the
    total mass), "bath" the bath-frame velocities. Why: collisions conserve P and only the bath
    damps it (rate beta, slow), so in a finite system a tagged velocity keeps a correlation
    ``(d T / M) exp(-beta t)`` through P (equal frictions) that the N -> infinity kinetic
    equation has not: +1/(N <m> beta) in D (1-2 % of the heavy species' D at N = 2000 in
    ``paper_default``, measured: D falls from 0.1004 at N = 500 to 0.0957 at N = 8000).
    Subtracting P/M removes it exactly for equal frictions (recipe 2), at leading order
    otherwise, and changes the rest by O(1/N). Without collisions use "bath" (then P carries
    no such correlation)."""
    if frame not in ("centre_of_mass", "bath"):
        raise ValueError(f"diffusion: frame = {frame!r}: allowed are 'centre_of_mass', 'bath'")
    L, n = _check(system, lag_step, max_lag, t_record, burn_in)
    d, ns = system.dimension, system.counts.size
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    c0, c1 = root.spawn(2)
    t_init = np.ones(ns) if t_init is None else np.asarray(t_init, dtype=np.float64)
    state = _initial_state(system, t_init, np.random.Generator(np.random.SFC64(c0)))
    rs = K.seed_state(c1)
    ki, wi, fi = K.ziggurat_tables()
    zeros_sd = np.zeros((ns, d))
    npt = system.npairs.size
    e_coll, w4, e_bath = np.zeros(ns), np.zeros(ns), np.zeros(ns)
    n_coll = np.zeros(npt, dtype=np.int64)
    n_cand, n_exceed, n_raise = (np.zeros(npt, dtype=np.int64) for _ in range(3))
    gmax_seen = np.zeros(npt)
    gmax = _gmax(system, t_init, None)
    off = system.offsets
    acc = VacfAccumulator(off, L, lag_step, d)
    m_row = np.repeat(system.masses, system.counts)[:, None]
    m_tot = float(m_row.sum())
    temps = np.zeros((n, ns))
    n_burn = int(math.ceil(burn_in / lag_step))
    t = 0.0
    for k in range(n_burn + n):
        t_next = (k + 1) * lag_step
        K.event_loop(t, t_next, state, off, system.masses, system.beta, system.var,
                     system.diff, zeros_sd, zeros_sd, False, system.pair_i, system.pair_j,
                     system.npairs, system.kpair, system.alpha_p, gmax, gmax_seen, rs, ki, wi,
                     fi, e_coll, w4, e_bath, n_coll, n_cand, n_exceed, n_raise, _GMAX_GROWTH)
        t = t_next
        K.synchronize(t, state, off, system.masses, system.beta, system.var, system.diff, rs,
                      ki, wi, fi, e_bath)
        v = state[:, :d]
        if frame == "centre_of_mass":
            v = v - (m_row * v).sum(axis=0) / m_tot
        tk = system.masses * np.add.reduceat(np.einsum("rd,rd->r", v, v), off[:-1]) \
            / (d * system.counts)
        gmax = _gmax(system, tk, gmax_seen)
        gmax_seen[:] = 0.0
        if k >= n_burn:
            temps[k - n_burn] = tk
            acc.add(v)
    return dict(series=acc.series(), vacf=acc.vacf(), temperature=temps, lag_step=lag_step,
                lags=L, dimension=d, n_species=ns, masses=system.masses.copy(),
                n_collisions=n_coll, exceed=n_exceed)


@dataclass(frozen=True)
class Diffusion:
    """Self-diffusion D_i^self, the kinetic temperatures T_i, their standard errors
    (batch means), the VACF ``<v(0) . v(t)>`` per species on ``lag``, ``tail`` = VACF(max_lag) /
    VACF(0), and the batch plans' messages (empty when adequate)."""

    self_diffusion: np.ndarray
    self_diffusion_stderr: np.ndarray
    temperature: np.ndarray
    temperature_stderr: np.ndarray
    lag: np.ndarray
    vacf: np.ndarray
    tail: np.ndarray
    messages: tuple = ()


def _mean_and_error(series):
    """Mean of each column and its batch-means standard error (statistics.batch_plan)."""
    means, errs, msgs = [], [], []
    for x in np.asarray(series).T:
        tau = st.integrated_autocorrelation_time(x, bias_correct=True)
        plan = st.batch_plan(x.size, tau)
        b = st.batch_values(x, plan.length, plan.batches)
        means.append(x.mean())
        errs.append(np.std(b, ddof=1) / math.sqrt(plan.batches) * plan.inflation)
        if plan.message:
            msgs.append(plan.message)
    return np.array(means), np.array(errs), msgs


def analyse(raw: dict) -> Diffusion:
    """Estimates and errors from the records of :func:`simulate_vacf`."""
    x = raw["series"]
    dm, de, m1 = _mean_and_error(x)
    tm, te, m2 = _mean_and_error(raw["temperature"])
    lag = np.arange(raw["lags"] + 1) * raw["lag_step"]
    vacf = raw["vacf"]
    return Diffusion(dm, de, tm, te, lag, vacf, vacf[:, -1] / vacf[:, 0], tuple(m1 + m2))


def run(scene, particles: int = 2000, time: float = 1000.0, lag_step: float | None = None,
        max_lag: float | None = None, burn_in: float | None = None, seed: int = 0,
        frame: str = "centre_of_mass") -> Diffusion:
    """Self-diffusion of every species of a force-free ``scene`` (isotropic friction bath).

    Defaults: ``lag_step`` = tau_c / 8 (tau_c the scene's mean free time at the coldest
    closure temperature, ``tau_c(T_b) sqrt(T_b / min T_i)``), ``max_lag`` = 10 / (
    beta_min + 1/tau_c x (smallest m_i / largest m_j ratio, at most 1)), ``burn_in`` = max_lag;
    the start is the Maxwellian closure's temperatures
    (:func:`dsmc_check.sampling.initial_temperatures`)."""
    if isinstance(scene, str) or hasattr(scene, "__fspath__"):
        from kinetic.scene import load_scene
        scene = load_scene(scene)
    system = system_from_scene(scene, int(particles))
    t_init = initial_temperatures(scene)
    # the mean free time at the coldest species' temperature (collisions slow as sqrt(T))
    tau_c = scene.mean_free_time() * math.sqrt(scene.bath_temperature / float(np.min(t_init)))
    if lag_step is None:
        lag_step = tau_c / 8.0
    if max_lag is None:
        m = system.masses
        slow = float(np.min(system.beta)) + min(1.0, m.min() / m.max()) / tau_c
        max_lag = 10.0 / slow
    if burn_in is None:
        burn_in = max_lag
    raw = simulate_vacf(system, time, lag_step, max_lag, seed, t_init, burn_in, frame)
    return analyse(raw)


def einstein_ratio(mobility, mobility_err, temperature, temperature_err, diffusion,
                   diffusion_err):
    """``E = mu T / D`` and its error (relative errors combined in quadrature)."""
    mu, t, dd = (np.asarray(a, dtype=np.float64) for a in (mobility, temperature, diffusion))
    e = mu * t / dd
    rel = np.sqrt((np.asarray(mobility_err) / mu) ** 2 + (np.asarray(temperature_err) / t) ** 2
                  + (np.asarray(diffusion_err) / dd) ** 2)
    return e, np.abs(e) * rel


def pulled_halves_scene(scene, force):
    """``scene`` with every species split into two identical halves, "<name>_plus" pulled by
    ``+force`` and "<name>_minus" by ``-force`` (a d-vector; docs/physics.md#anisotropy): in
    linear response each half drifts at ``+-F`` times the tagged-particle mobility and the gas
    as a whole is not dragged (see the module docstring)."""
    from kinetic.scene.model import Scene
    f = [float(x) for x in force]
    if len(f) != scene.dimension or not any(f) or not all(math.isfinite(x) for x in f):
        raise ValueError(f"force = {force}: need {scene.dimension} finite components, not all "
                         "zero")
    d = scene.to_dict()
    halves = []
    for sign, tag in ((1.0, "plus"), (-1.0, "minus")):
        for s in d["species"]:
            c = dict(s)
            c["name"] = f"{s['name']}_{tag}"
            c["density"] = 0.5 * s["density"]
            c["force"] = [sign * x for x in f]
            halves.append(c)
    d["species"] = halves
    r = d.get("collisions", {}).get("restitution")
    if isinstance(r, (list, tuple)):  # a matrix: the halves collide like their originals
        rows = [list(row) + list(row) for row in r]
        d["collisions"] = dict(d["collisions"], restitution=rows + rows)
    return Scene.from_dict(d, f"{scene.name}_pulled_halves")


def tagged_mobility(ds, force, axis: int = 0):
    """``(mu, err)`` per original species from a grid or DSMC dataset of
    :func:`pulled_halves_scene`: ``mu_i = (u_plus - u_minus) / (2 F)`` along ``axis``; the
    error from the dataset's ``drift_velocity_error`` (grid) or ``drift_velocity_stderr``
    (DSMC), the halves' errors combined as independent."""
    u = np.asarray(ds["drift_velocity"].values)[:, axis]
    key = "drift_velocity_error" if "drift_velocity_error" in ds else "drift_velocity_stderr"
    e = np.asarray(ds[key].values)[:, axis]
    f = float(force[axis])
    s = u.size // 2
    mu = (u[:s] - u[s:]) / (2.0 * f)
    err = np.sqrt(e[:s] ** 2 + e[s:] ** 2) / (2.0 * abs(f))
    return mu, err


def einstein_row(scene, forces=(0.01, 0.1), preset="quick", particles=2000, time=2000.0,
                 mobility_particles=4000, mobility_time=4000.0, seed=0) -> dict:
    """One row of the Einstein-ratio table for a force-free ``scene`` (2-D, friction bath).

    D_i^self and T_i from :func:`run` (``particles``, ``time``); the tagged mobility on the
    Cartesian grid (``kinetic.anisotropic.solve``, ``preset``) of :func:`pulled_halves_scene`
    at the two forces ``forces`` x ``sqrt(min T_i / T_b)`` along x (the second also in the
    DSMC, ``mobility_particles`` for ``mobility_time``); the closure's (Maxwellian mutual
    friction) ``M_ii - M_i,i+S``. ``E_grid`` uses the grid mobility at the smaller force,
    ``E_dsmc`` the DSMC's; ``linearity`` = grid mobility at the larger force / smaller - 1."""
    from kinetic import anisotropic as an

    from . import homogeneous
    S = scene.n_species
    scale = math.sqrt(float(np.min(initial_temperatures(scene))) / scene.bath_temperature)
    fs = [float(f) * scale for f in forces]
    dif = run(scene, particles=particles, time=time, seed=seed)
    grid = []
    for f in fs:
        ds = an.solve(pulled_halves_scene(scene, [f, 0.0]), preset)
        grid.append(tagged_mobility(ds, [f, 0.0]))
    halves = pulled_halves_scene(scene, [fs[-1], 0.0])
    M = an.closure_mobility(halves, temperatures=np.concatenate([dif.temperature] * 2))
    mu_cl = np.diag(M)[:S] - np.diag(M, S)
    dm = homogeneous.run(halves, particles=mobility_particles, time=mobility_time,
                         seed=seed + 1, progress=False)
    mu_d = tagged_mobility(dm, [fs[-1], 0.0])
    args = (dif.temperature, dif.temperature_stderr, dif.self_diffusion,
            dif.self_diffusion_stderr)
    return dict(forces=fs, temperature=(dif.temperature, dif.temperature_stderr),
                diffusion=(dif.self_diffusion, dif.self_diffusion_stderr), grid=grid,
                closure=mu_cl, dsmc=mu_d, E_grid=einstein_ratio(*grid[0], *args),
                E_dsmc=einstein_ratio(*mu_d, *args), E_closure=einstein_ratio(
                    mu_cl, 0.0 * mu_cl, *args), linearity=grid[1][0] / grid[0][0] - 1.0,
                tail=dif.tail, messages=dif.messages, diffusion_result=dif)
