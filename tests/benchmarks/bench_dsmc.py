"""Benchmark of the homogeneous DSMC (a script, not a test): prints figures for the README/note.

    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/bench_dsmc.py [--quick]

1. compile time (cold numba cache, in a subprocess) and warm start;
2. throughput: accepted inelastic collisions per second on one core, default scene, 1e5 particles;
3. default run (DEFAULT_PARTICLES, DEFAULT_TIME_MFT): T_1/T_2, its standard error, wall time;
4. finite-N bias: T_1/T_2 +- stderr for 1e3, 1e4, 1e5 particles at equal cost (N * time fixed);
5. error-model check: spread of T_1/T_2 over 20 seeds against the mean reported stderr.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def main(quick: bool = False):
    from kinetic.closure import closure_temperatures
    from kinetic.scene import load_scene
    from dsmc_check import homogeneous as H

    sc = load_scene("paper_default")
    tau = sc.mean_free_time()
    print(f"scene {sc.name}: tau_c = {tau}, closure T_1/T_2 = "
          f"{closure_temperatures(sc).temperature_ratio:.6f}")

    # 1. compile time
    with tempfile.TemporaryDirectory() as cache:
        code = ("import time; t=time.perf_counter(); from dsmc_check import homogeneous as H; "
                "from kinetic.scene import load_scene; s=load_scene('paper_default'); "
                "H.run(s, particles=200, time=1.0, progress=False); "
                "print(time.perf_counter()-t)")
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout.split()[-1])
        warm = float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                    text=True, check=True).stdout.split()[-1])
    print(f"compile: first call with a cold cache {cold:.1f} s, with a warm cache {warm:.1f} s "
          f"(import + tiny run)")

    # 2. throughput: several runs after a warm-up; wall time and this thread's CPU time (the
    # CPU figure is the per-core throughput when other processes share the machine)
    n = 100_000
    system = H.system_from_scene(sc, n)
    t0 = H.initial_temperatures(sc)
    H.simulate(system, 2 * tau, 2 * tau, 0, t0)
    wall_r, cpu_r = [], []
    ncoll = ncand = nexc = 0
    for k in range(3 if quick else 7):
        c0 = time.thread_time()
        rec = H.simulate(system, (20 if quick else 50) * tau, 2 * tau, 1 + k, t0)
        cpu = time.thread_time() - c0
        nc = int(rec["n_coll"].sum())
        wall_r.append(nc / rec["wall"])
        cpu_r.append(nc / cpu)
        ncoll += nc
        ncand += int(rec["n_cand"].sum())
        nexc += int(rec["n_exceed"].sum())
    for name, r in (("wall", wall_r), ("cpu", cpu_r)):
        print(f"throughput (N = {n}, one core, {len(r)} runs, {name} time): median "
              f"{np.median(r):.3g}, min {np.min(r):.3g}, max {np.max(r):.3g} inelastic "
              f"collisions/s")
    print(f"  {ncand / ncoll:.2f} candidates per collision, {ncoll} collisions; majorant "
          f"exceedances {nexc}")

    # 3. default run
    t = time.perf_counter()
    ds = H.run(sc, progress=False)
    w = time.perf_counter() - t
    print(f"default run (N = {ds.attrs['particles']}, time = {ds.attrs['time']:.4g} = "
          f"{H.DEFAULT_TIME_MFT:g} tau_c, seed 0): T_1/T_2 = {float(ds.temperature_ratio):.5f} "
          f"+- {float(ds.temperature_ratio_stderr):.2g}, T = {ds.temperature.values}, "
          f"a2 = {ds.a2.values} +- {ds.a2_stderr.values}, wall {w:.1f} s, status "
          f"{int(ds.status)} {ds.attrs['message']!r}, tau_int = "
          f"{ds.attrs['autocorrelation_time']:.3g}, batches {ds.attrs['batches']} x "
          f"{ds.attrs['batch_length']}, equilibration at t = {ds.attrs['equilibration_time']:.3g}")

    # 4. finite-N bias at equal cost
    budget = (2e7 if quick else 1.2e8) * tau       # N * time
    print("finite-N bias (equal cost N * time):")
    print(f"  {'N':>8} {'time/tau_c':>11} {'T_1/T_2':>10} {'stderr':>9} {'wall s':>7}")
    for n in (1_000, 10_000, 100_000):
        ds = H.run(sc, particles=n, time=budget / n, seed=5, progress=False)
        print(f"  {n:>8} {budget / n / tau:>11.0f} {float(ds.temperature_ratio):>10.5f} "
              f"{float(ds.temperature_ratio_stderr):>9.2g} {float(ds.wall_time):>7.1f}")

    # 5. seed scatter
    r, e = [], []
    for s in range(20):
        ds = H.run(sc, particles=2000, time=600 * tau, seed=100 + s, progress=False)
        r.append(float(ds.temperature_ratio))
        e.append(float(ds.temperature_ratio_stderr))
    spread, me = float(np.std(r, ddof=1)), float(np.mean(e))
    print(f"seed scatter (20 runs, N = 2000, 600 tau_c): mean T_1/T_2 = {np.mean(r):.5f}, "
          f"spread {spread:.3g}, mean reported stderr {me:.3g}, ratio {spread / me:.2f}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
