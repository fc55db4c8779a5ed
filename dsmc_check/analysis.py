"""Estimates and error bars of a homogeneous DSMC run (one or several replicas) -> dataset.

Input: the raw per-sample records of :func:`dsmc_check.homogeneous.simulate`, one per replica.
Steps (per replica): fixed burn-in, MSER-5 truncation, integrated autocorrelation time of the
slowest monitored series, batches (:mod:`dsmc_check.statistics`).  Replicas are independent
runs of the same system with their own seeds: their used samples are pooled for the central
values and their batches pooled for the standard errors (batches of different replicas are
independent), and the scatter of the per-replica estimates is checked against their own
errors.

Driven scenes: observables are nonlinear functions of time-averaged moments (docs/physics.md#observables);
a batch's value is the same function of the batch's averages.  Freely cooling scenes
(``recipe = "none"``, inelastic): the temperature decays, so each snapshot is scaled by its own
temperatures first: per-snapshot ``T_1/T_2``, ``a2 = <c^4>/<c^4>_M - 1``, ``a3`` (c scaled by
the snapshot's own ``T_i``), cooling rate, then time averages of these.  Their steady part
estimates the homogeneous cooling state (docs/physics.md#cooling-state); MSER is applied to the scaled series.

``dataset`` is longer than 80 lines because it writes every estimate of the homogeneous DSMC
with its CF attributes in one place (a flat list of variables, no logic to split).
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import statistics as st

__all__ = ["estimates", "dataset", "is_cooling"]


def is_cooling(system) -> bool:
    """No bath and inelastic collisions: the temperature decays (freely cooling)."""
    return bool(system.no_bath and np.any(system.alpha_p < 1))


def estimates(system, mom, ecoll, w4, ebath, dt):
    """Observables from (batch-)averaged records.

    ``mom`` (..., S, 3) mean ``<|v|^2>, <|v|^4>, <|v|^6>``; ``ecoll``, ``w4``, ``ebath`` (..., S)
    mean per-interval sums (interval length ``dt``).  Returns a dict of arrays (..., S) or (...):
    T_i = m_i <v^2>/d; T_1/T_2; a2, a3 (docs/physics.md#observables); cooling rate zeta_i from
    ``zeta_i T_i = -2 dE_coll,i / (d N_i dt)``; bath power per particle ``dE_bath,i/(N_i dt)``;
    energy_residual (``zeta_i T_i + 2 beta_i T_i - 2 m_i D_i``) / ``(2 m_i D_i)`` and
    fourth_moment_residual of docs/physics.md#exact-identities relative to ``4 (d+2) D_i <v^2>``.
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


def _general_estimates(system, x, dt):
    """:func:`estimates` plus per-axis temperatures ``m_i <(v_k - u_ik)^2>`` and drift
    velocities ``u_ik`` for a general bath, whose energy balance (docs/physics.md#anisotropy) is
    ``zeta_i T_i = (2/d) (beta_i (sum_k T_k - m_i <|v|^2>) + F_i . u_i)`` with the bath-frame
    ``<|v|^2> = <|v - u_i|^2> + |u_i|^2``."""
    est = estimates(system, x["mom"], x["ecoll"], x["w4"], x["ebath"], dt)
    if not system.general:
        return est
    d = system.dimension
    m = system.masses
    u = x["drift_t"]
    est["temperature_axis"] = m[:, None] * x["axis_t"]
    est["drift_velocity"] = u
    v2 = x["mom"][..., 0] + np.sum(u * u, axis=-1)
    fu = np.sum(system.forces * u, axis=-1)
    inj = (2.0 / d) * (system.beta * (np.sum(system.axis_temperatures) - m * v2) + fu)
    zt = est["cooling_rate"] * est["temperature"]
    scale = (2.0 / d) * system.beta * np.sum(system.axis_temperatures) + np.abs(fu)
    est["energy_residual"] = (zt - inj) / scale
    est["fourth_moment_residual"] = np.full_like(zt, np.nan)
    return est


def _records(system, rec):
    """Per-sample records and the estimator ``f(averages) -> dict`` for one replica."""
    x = {"mom": rec["moments"], "ecoll": rec["e_coll"], "w4": rec["w4_coll"],
         "ebath": rec["e_bath"]}
    if system.general:
        x["drift_t"] = rec["drift_t"]
        x["axis_t"] = rec["axis_t"]
    dt = rec["sample_interval"]
    if is_cooling(system):  # per-snapshot estimates first, then plain averages
        with np.errstate(divide="ignore", invalid="ignore"):
            per = estimates(system, x["mom"], x["ecoll"], x["w4"], x["ebath"], dt)
        return per, (lambda mean: dict(mean))
    return x, (lambda mean: _general_estimates(system, mean, dt))


def _monitored(system, rec, k_burn):
    """Series for equilibration and autocorrelation: T_i and T_1/T_2; freely cooling: the
    scaled per-snapshot <c^4> ratio and T_i / T (T the mean over particles)."""
    d = system.dimension
    mom = rec["moments"]
    temp_t = system.masses * mom[:, :, 0] / d
    ns = temp_t.shape[1]
    if is_cooling(system):
        with np.errstate(divide="ignore", invalid="ignore"):
            r4 = d * mom[:, :, 1] / ((d + 2) * mom[:, :, 0] ** 2)
            x = system.counts / system.counts.sum()
            tmix = temp_t @ x
            series = [r4[k_burn:, i] for i in range(ns)]
            if ns > 1:
                series += [temp_t[k_burn:, i] / tmix[k_burn:] for i in range(ns)]
        return series
    series = [temp_t[k_burn:, i] for i in range(ns)]
    if ns > 1:
        series.append(temp_t[k_burn:, 0] / temp_t[k_burn:, 1])
    return series


def _equilibrate(system, rec, cfg):
    """``(k0, equilibrated, tau)`` of one replica: burn-in, MSER-5 truncation, the slowest
    integrated autocorrelation time of the monitored series (samples)."""
    m_done = rec["n_done"]
    dt = rec["sample_interval"]
    k_burn = min(m_done, int(math.ceil(cfg["burn_in"] / dt - 1e-9)))
    series = _monitored(system, rec, k_burn)
    k_mser, equilibrated = 0, m_done - k_burn >= 2
    for s_ in series:
        kk, ok = st.mser_truncation(s_)
        k_mser = max(k_mser, kk)
        equilibrated = equilibrated and ok
    used = m_done - k_burn - k_mser
    taus = ([st.integrated_autocorrelation_time(s_[k_mser:], bias_correct=True)
             for s_ in series] if used >= 4 else [])
    tau = float(np.nanmax(taus)) if taus and np.any(np.isfinite(taus)) else math.nan
    return k_burn + k_mser, equilibrated, tau


def _nan_like(est):
    return {k: np.full(np.shape(v), np.nan) for k, v in est.items()}


def _combine(system, recs, parts):
    """Central values and standard errors from all replicas (pooled samples and batches)."""
    xs, f = zip(*[_records(system, rec) for rec in recs])
    f = f[0]
    used = [rec["n_done"] - k0 for rec, (k0, _, _) in zip(recs, parts)]
    taus = [tau for _, _, tau in parts]
    tau = float(np.nanmax(taus)) if np.any(np.isfinite(taus)) else math.nan
    total = sum(used)
    keys = xs[0].keys()
    if total >= 1:
        if len(recs) == 1:
            k0 = parts[0][0]
            mean = {k: xs[0][k][k0:].mean(axis=0) for k in keys}
        else:
            mean = {k: sum(x[k][p[0]:].sum(axis=0) for x, p in zip(xs, parts)) / total
                    for k in keys}
        est = f(mean)
    else:
        shape = {k: xs[0][k].shape[1:] for k in keys}
        est = _nan_like(f({k: np.full(shape[k], np.nan) for k in keys}))
    plan = st.batch_plan(min(used) if used else 0, tau, replicas=len(recs))
    if total >= 2 and plan.batches >= 2:
        bvals = []
        for x, p, n in zip(xs, parts, used):
            nb = n // plan.length
            if nb >= 1:
                bvals.append({k: st.batch_values(x[k][p[0]:], plan.length, nb) for k in keys})
        pooled = {k: np.concatenate([b[k] for b in bvals], axis=0) for k in keys}
        nbt = pooled[next(iter(keys))].shape[0]
        bv = f(pooled)
        err = {k: np.std(v, axis=0, ddof=1) / math.sqrt(nbt) * plan.inflation
               for k, v in bv.items()}
    else:
        nbt = 0
        err = _nan_like(est)
    return est, err, plan, nbt, used, tau


def _replica_check(system, recs, parts, est, err):
    """Per-replica estimates of T_i (and T_1/T_2) against the combined value: ``chi^2`` per
    degree of freedom of their scatter with their own errors; the factor applied to the
    combined errors where the scatter is larger than they say (p < 0.01)."""
    from scipy.special import chdtrc  # chi^2 survival function (scipy.stats costs ~0.9 s)

    names = ["temperature"] + (["temperature_ratio"] if system.counts.size > 1 else [])
    vals, errs = [], []
    for rec, p in zip(recs, parts):
        e1, r1, *_ = _combine(system, [rec], [p])
        vals.append(np.concatenate([np.ravel(e1[n]) for n in names]))
        errs.append(np.concatenate([np.ravel(r1[n]) for n in names]))
    vals, errs = np.array(vals), np.array(errs)
    if not np.all(np.isfinite(vals)) or not np.all(errs > 0):
        return math.nan, 1.0, vals
    c = np.concatenate([np.ravel(est[n]) for n in names])
    dof = (len(recs) - 1) * c.size
    x2 = float(np.sum(((vals - c) / errs) ** 2))
    factor = math.sqrt(x2 / dof) if chdtrc(dof, x2) < 0.01 else 1.0
    return x2 / dof, max(1.0, factor), vals


def dataset(scene, system, recs, cfg, wall, kd):
    """The shared-schema dataset of one run made of ``recs`` (one record per replica)."""
    d = system.dimension
    ns = system.counts.size
    dt = cfg["sample_interval"]
    nrep = len(recs)
    msgs = []
    status = kd.STATUS_OK
    parts = [_equilibrate(system, rec, cfg) for rec in recs]
    equilibrated = all(p[1] for p in parts)
    m_done = min(rec["n_done"] for rec in recs)
    k0 = max(p[0] for p in parts)
    mom0 = np.mean([rec["moments"][:m_done] for rec in recs], axis=0)
    temp_t = system.masses * mom0[:, :, 0] / d if m_done else np.zeros((0, ns))
    tgrid = dt * np.arange(1, m_done + 1)
    if not equilibrated:
        status = kd.STATUS_NOT_CONVERGED
        msgs.append("equilibration not detected (MSER-5 truncation at the end of its search "
                    "range): run longer")
    if is_cooling(system):
        msgs.append("no bath: freely cooling, the temperatures decay in time (temperature is "
                    "their time average over the used samples); temperature_ratio, a2, a3 "
                    "and cooling_rate are time averages of per-snapshot values, each snapshot "
                    "scaled by its own temperatures, and estimate the homogeneous cooling "
                    "state once the scaled series are steady (MSER-5 on them)")
    msgs.extend(system.notes)

    est, err, plan, nbt, used, tau = _combine(system, recs, parts)
    if min(used) >= 2 and not plan.adequate:
        status = kd.STATUS_NOT_CONVERGED
        msgs.append(plan.message)
    scatter = math.nan
    if nrep > 1 and min(used) >= 2 and plan.batches >= 2:
        scatter, factor, _ = _replica_check(system, recs, parts, est, err)
        if factor > 1.0:
            err = {k: v * factor for k, v in err.items()}
            status = kd.STATUS_NOT_CONVERGED
            msgs.append(f"the {nrep} replicas scatter more than their error bars say "
                        f"(chi^2/dof = {scatter:.3g}): errors inflated by {factor:.3g}")
    interrupted = any(rec["interrupted"] for rec in recs)
    if interrupted:
        status = kd.STATUS_NOT_CONVERGED
        msgs.insert(0, f"interrupted at t = {m_done * dt:.6g} of {cfg['time']:.6g}; "
                       f"statistics from the samples taken")
    if min(used) < 2:
        status = kd.STATUS_FAILED if m_done == 0 else kd.STATUS_NOT_CONVERGED
        msgs.append("fewer than 2 samples after equilibration: no statistics")
    if not np.any(np.isfinite(est["temperature"])):
        status = kd.STATUS_FAILED
        msgs.append("no finite result")
    n_exceed = int(sum(rec["n_exceed"].sum() for rec in recs))
    n_cand = int(sum(rec["n_cand"].sum() for rec in recs))
    if n_exceed:
        msgs.append(f"majorant exceeded by {n_exceed} of {n_cand} candidates "
                    f"({n_exceed / max(n_cand, 1):.2g}); each was accepted and its bound "
                    f"raised (collision kernel min(|g|, g_max) until then, exact afterwards)")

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
    if system.general:
        ax = ("species", "axis")
        for name, long in (("temperature_axis", "partial temperature per axis "
                                                "m_i <(v_k - u_ik)^2>"),
                           ("drift_velocity", "mean velocity u_ik of species i along axis k")):
            kd.set_var(ds, name, ax, est[name], long_name=long, units="1")
            kd.set_var(ds, name + "_stderr", ax, err[name],
                       long_name="standard error of the " + long, units="1")
    if nrep > 1:
        _, _, vals = _replica_check(system, recs, parts, est, err) if plan.batches >= 2 else \
            (None, None, None)
        if vals is not None:
            kd.set_var(ds, "temperature_replica", ("replica", "species"), vals[:, :ns],
                       long_name="partial temperature of each replica", units="1")
    _histograms(ds, system, recs, parts, kd)
    _attrs(ds, system, recs, parts, cfg, wall, dict(
        status=status, msgs=msgs, k0=k0, used=sum(used), tau=tau, plan=plan, nbt=nbt,
        equilibrated=equilibrated, scatter=scatter, m_done=m_done, interrupted=interrupted,
        n_exceed=n_exceed, n_cand=n_cand), kd)
    return ds


def _histograms(ds, system, recs, parts, kd):
    """Speed and component histograms over the used samples (histogram blocks wholly after
    each replica's truncation point), summed over replicas."""
    d = system.dimension
    sc = 0
    cc = 0
    n_hist = 0
    for rec, (k0, _, _) in zip(recs, parts):
        hblk = rec["hist_block"]
        hb0 = int(math.ceil(k0 / hblk))
        hb1 = int(math.ceil(rec["n_done"] / hblk))
        sc = sc + rec["speed_counts"][hb0:hb1].sum(axis=0)
        cc = cc + rec["comp_counts"][hb0:hb1].sum(axis=0)
        n_hist += max(0, rec["n_done"] - hb0 * hblk)
    tot = system.counts.astype(np.float64)[:, None] * n_hist
    dc = np.diff(kd.SPEED_EDGES)[None, :]
    dw = np.diff(kd.COMPONENT_EDGES)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        kd.set_var(ds, "speed_counts", ("species", "c_bin"), sc)
        kd.set_var(ds, "speed_pdf", ("species", "c_bin"), sc / (tot * dc),
                   normalisation="counts / (N_i samples bin_width); all speeds counted in N_i")
        kd.set_var(ds, "component_counts", ("species", "w_bin"), cc)
        kd.set_var(ds, "component_pdf", ("species", "w_bin"), cc / (tot * d * dw),
                   normalisation="counts / (d N_i samples bin_width), pooled over components")


def _attrs(ds, system, recs, parts, cfg, wall, a, kd):
    dt = cfg["sample_interval"]
    ncoll_used = int(sum(rec["n_coll"][p[0]:].sum() for rec, p in zip(recs, parts)
                         if rec["n_done"] - p[0] > 0))
    ncoll_all = int(sum(rec["n_coll"].sum() for rec in recs))
    rwall = max(rec["wall"] for rec in recs)
    kd.set_var(ds, "collisions", (), ncoll_all, long_name="accepted (inelastic) collisions")
    kd.set_var(ds, "wall_time", (), wall)
    kd.set_status(ds, a["status"], "; ".join(a["msgs"]))
    tau, plan = a["tau"], a["plan"]
    ds.attrs.update({
        "seed": int(cfg["seed"]), "particles": int(system.n_total),
        "particles_per_species": json.dumps([int(c) for c in system.counts]),
        "replicas": len(recs),
        "time": float(cfg["time"]), "time_simulated": float(a["m_done"] * dt),
        "sample_interval": float(dt), "mean_free_time": float(cfg["tau_c"]),
        "volume": float(system.volume), "burn_in": float(cfg["burn_in"]),
        "equilibration_time": float(a["k0"] * dt), "equilibrated": int(bool(a["equilibrated"])),
        "samples": int(sum(rec["n_done"] for rec in recs)), "samples_used": int(a["used"]),
        "autocorrelation_time": float(tau * dt) if np.isfinite(tau) else -1.0,
        "autocorrelation_time_samples": float(tau) if np.isfinite(tau) else -1.0,
        "batch_length": int(plan.length), "batches": int(a["nbt"]),
        "stderr_inflation": float(plan.inflation),
        "replica_chi2_per_dof": float(a["scatter"]) if np.isfinite(a["scatter"]) else -1.0,
        "collisions": ncoll_all, "collisions_used": ncoll_used,
        "candidates": int(a["n_cand"]),
        "majorant_exceedances": int(a["n_exceed"]),
        "majorant_raises": int(sum(rec["n_raise"].sum() for rec in recs)),
        "majorant_max": json.dumps([float(g) for g in np.max([r["gmax_max"] for r in recs],
                                                             axis=0)]),
        "collisions_per_second": float(ncoll_all / sum(r["wall"] for r in recs))
        if rwall > 0 else 0.0,
        "cpu_seconds_per_replica": json.dumps([round(float(r.get("cpu", 0.0)), 4)
                                                for r in recs]),
        "interrupted": int(a["interrupted"]),
        "rng": "xoshiro256** state per sampling interval seeded from SeedSequence(seed).spawn "
               "(replica r of several: SeedSequence(seed).spawn(R)[r]); ziggurat normals; "
               "initial state numpy SFC64",
        "algorithm": "continuous-time DSMC (Poisson thinning at a majorant rate per species pair,"
                     " exact Ornstein-Uhlenbeck bath propagator applied lazily per particle)",
        "majorant": "no bath: exact (bound >= v_max,i + v_max,j kept at all times); bath: "
                    "exceeding candidates accepted and the bound raised (kernel "
                    "min(|g|, g_max) until then)",
        "stderr_method": st.BATCH_METHOD,
    })
