"""Would a time-stepped DSMC be faster at equal bias?  (a script, not a test)

    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/dsmc_time_step.py [SCENE]

The DSMC of ``dsmc_check`` has no time step: collisions by Poisson thinning at a majorant rate,
the Ornstein-Uhlenbeck bath applied exactly and lazily to the two candidates (kernels.py).  Its
cost per collision is (cost per candidate) / (acceptance), and the acceptance is limited to
about ``E|g| / g_max`` (~18 % on the default scene) because the bath noise a particle has
collected since it was last touched is unknown until it is drawn, so no per-particle speed
bound (speed classes) can be rigorous.

A time-stepped scheme (bath over the whole system every step h, collisions in between with the
velocities frozen but otherwise exact) could use speed-class majorants and cheap rejections, but
pays a sweep over all N particles per step and a splitting bias.  This script measures both
ingredients on the same scene:

1. the Strang and Lie splitting bias of ``T_1/T_2`` as a function of h, in the Maxwellian
   closure's temperature equations (docs/physics.md#closure: ``dT_i/dt = 2 beta_i (T_b - T_i) - zeta_i T_i``;
   bath flow exact, collision flow integrated to 1e-12): a mean-field estimate of the leading
   splitting error of the particle scheme;
2. the measured cost of one bath sweep per particle (``kernels.synchronize``) and the measured
   collisions per particle per unit time, hence the sweep cost per collision at each h, to
   compare with the measured cost per collision of the exact scheme.
"""
from __future__ import annotations

import sys
import time

import numpy as np


def splitting_bias(scene, steps_mft):
    """Relative error of ``T_1/T_2`` of the Strang and Lie split closure dynamics at steps h."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import fsolve

    from kinetic.closure import closure_temperatures, cooling_terms

    exact = np.asarray(closure_temperatures(scene).temperature)
    beta = np.asarray(scene.friction, dtype=float)
    tb = scene.bath_temperature

    def bath(t, h):
        return tb + (t - tb) * np.exp(-2.0 * beta * h)

    def coll(t, h):
        return solve_ivp(lambda _, y: -cooling_terms(scene, y), (0.0, h), t, rtol=1e-12,
                         atol=1e-15).y[:, -1]

    def fixed(step):
        return fsolve(lambda t: step(t) - t, exact, xtol=1e-13)

    r0 = exact[0] / exact[1]
    out = []
    for hm in steps_mft:
        h = hm * scene.mean_free_time()
        ts = fixed(lambda t: bath(coll(bath(t, h / 2), h), h / 2))
        tl = fixed(lambda t: coll(bath(t, h), h))
        out.append((hm, ts[0] / ts[1] / r0 - 1.0, tl[0] / tl[1] / r0 - 1.0))
    return out


def main(scene_name="paper_default"):
    import warnings

    from dsmc_check import homogeneous as H
    from dsmc_check import kernels as K
    from kinetic.scene import load_scene

    warnings.filterwarnings("ignore", category=RuntimeWarning)
    sc = load_scene(scene_name)
    tau = sc.mean_free_time()
    if sc.n_species < 2 or sc.bath.recipe == "none":
        raise SystemExit("needs a scene with two or more species and a bath")

    # 2. measured costs of the exact scheme and of one sweep
    n = 100_000
    system = H.system_from_scene(sc, n)
    t0 = H.initial_temperatures(sc)
    H.simulate(system, 4 * tau, 2 * tau, 0, t0)          # compile + relax
    per_coll, coll_rate = [], []
    for k in range(5):
        c0 = time.thread_time()
        rec = H.simulate(system, 20 * tau, 2 * tau, 1 + k, t0)
        cpu = time.thread_time() - c0
        nc = int(rec["n_coll"].sum())
        per_coll.append(cpu / nc)
        coll_rate.append(2.0 * nc / (n * 20 * tau))      # collisions per particle per time
    state = np.zeros((system.n_total, system.dimension + 1))
    state[:, :system.dimension] = np.random.default_rng(0).standard_normal(
        (system.n_total, system.dimension))
    ki, wi, fi = K.ziggurat_tables()
    rs = K.seed_state(np.random.SeedSequence(1))
    eb = np.zeros(system.counts.size)
    sweep = []
    for k in range(1, 12):
        c0 = time.thread_time()
        K.synchronize(k * 0.01 * tau, state, system.offsets, system.masses, system.beta,
                      system.var, system.diff, rs, ki, wi, fi, eb)
        sweep.append((time.thread_time() - c0) / system.n_total)
    sweep_ns = 1e9 * float(np.median(sweep[1:]))
    exact_ns = 1e9 * float(np.median(per_coll))
    nu = float(np.median(coll_rate))

    print(f"scene {sc.name}: tau_c = {tau:g}, N = {n}, one core")
    print(f"exact continuous-time scheme: {exact_ns:.0f} ns per collision "
          f"({1e3 / exact_ns:.2f}e6 collisions/s, median of 5 runs of 20 tau_c)")
    print(f"collisions per particle per tau_c: {nu * tau:.3f}; one bath sweep: {sweep_ns:.1f} "
          f"ns per particle")
    print()
    print("| h / tau_c | Strang bias of T_1/T_2 | Lie bias of T_1/T_2 | sweep cost per collision "
          "[ns] |")
    print("|---|---|---|---|")
    for hm, bs, bl in splitting_bias(sc, (0.05, 0.1, 0.25, 0.5, 1.0)):
        # one sweep per step; N nu h / 2 collisions per step
        per = sweep_ns / (0.5 * nu * hm * tau)
        print(f"| {hm:g} | {bs:+.2e} | {bl:+.2e} | {per:.0f} |")


if __name__ == "__main__":
    main(*(sys.argv[1:2]))
