"""Long multi-seed DSMC against the grid solver on one scene (a script, not a test).

    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/dsmc_vs_grid.py \
        [--scene paper_default] [--seeds 8] [--budget 5e8] [--workers 2] [--out DIR]

For each N in (2e4, 5e4, 1e5) it runs ``--seeds`` independent DSMC runs at equal cost
(N * time = budget * tau_c, so 1e5 particles run 800 time units on the default scene), in a
pool of ``--workers`` processes (each run serial), and the grid solver at the fine preset.  It
prints, per N, the seed mean of T_1/T_2 and a2 with the error of the mean (from the reported
standard errors), the seed scatter over the mean reported error, and z = (DSMC - grid)/se; then a
weighted fit ``T_1/T_2(N) = c0 + c1/N`` (finite-N bias of the Kac system) and z of the N -> inf
value against the grid.  The runs are written to ``--out`` (netCDF, one per run) and a rerun
skips runs already there (same seed, same N, same time).  About 10 minutes on 2 cores with the
defaults.
"""
from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

NS = (20_000, 50_000, 100_000)


def _one(args):
    scene_name, n, t, seed, path = args
    import xarray as xr

    from dsmc_check import homogeneous as H
    from kinetic import dataset as kd

    if os.path.exists(path):          # reuse a finished run only if it is the same run
        with xr.open_dataset(path) as old:
            same = (int(old.attrs["particles"]) == n and int(old.attrs["seed"]) == seed
                    and abs(float(old.attrs["time"]) / t - 1.0) < 1e-9)
        if not same:
            os.remove(path)
    if not os.path.exists(path):
        ds = H.run(scene_name, particles=n, time=t, seed=seed, progress=False)
        kd.write_dataset(ds, path)
    with xr.open_dataset(path) as ds:
        return (n, seed, float(ds.temperature_ratio), float(ds.temperature_ratio_stderr),
                ds.a2.values.copy(), ds.a2_stderr.values.copy(), float(ds.wall_time))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="paper_default")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--budget", type=float, default=5e8, help="N * time / tau_c per run")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="dsmc_vs_grid_runs")
    a = ap.parse_args(argv)

    from kinetic.scene import load_scene
    from kinetic.methods.grid import solve

    sc = load_scene(a.scene)
    tau = sc.mean_free_time()
    g = solve(sc, preset="fine")
    gr, gre = float(g.temperature_ratio), float(g.temperature_ratio_error)
    ga2, ga2e = g.a2.values, g.a2_error.values
    os.makedirs(a.out, exist_ok=True)
    jobs = [(a.scene, n, a.budget * tau / n, s, os.path.join(a.out, f"n{n}_s{s}.nc"))
            for n in NS for s in range(1, a.seeds + 1)]
    with ProcessPoolExecutor(a.workers) as pool:
        res = list(pool.map(_one, jobs))

    print(f"scene {sc.name}; grid (fine): T_1/T_2 = {gr:.6f} +- {gre:.1e}, a2 = "
          f"{np.array2string(ga2, precision=6)} +- {np.array2string(ga2e, precision=1)}")
    print(f"DSMC: {a.seeds} seeds per N, N * time = {a.budget:g} tau_c; '+-' error of the seed "
          "mean; z = (DSMC - grid) / sqrt(se_dsmc^2 + se_grid^2)")
    print()
    print("| N | time [tau_c] | T_1/T_2 | scatter / reported se | z | a2 light | z | a2 heavy | z |")
    print("|---|---|---|---|---|---|---|---|---|")
    fit = []
    for n in NS:
        rows = [r for r in res if r[0] == n]
        r = np.array([x[2] for x in rows])
        e = np.array([x[3] for x in rows])
        a2 = np.array([x[4] for x in rows])
        a2e = np.array([x[5] for x in rows])
        m, se = r.mean(), np.sqrt((e ** 2).sum()) / r.size
        am, ae = a2.mean(axis=0), np.sqrt((a2e ** 2).sum(axis=0)) / r.size
        z = (m - gr) / np.hypot(se, gre)
        za = (am - ga2) / np.hypot(ae, ga2e)
        sc_ratio = r.std(ddof=1) / e.mean() if r.size > 1 else float("nan")
        cells = " | ".join(f"{am[i]:.5f} +- {ae[i]:.1e} | {za[i]:+.2f}" for i in range(min(2, am.size)))
        print(f"| {n} | {a.budget / n:.0f} | {m:.6f} +- {se:.1e} | {sc_ratio:.2f} | {z:+.2f} | "
              f"{cells} |")
        fit.append((1.0 / n, m, se))
    x = np.array(fit)
    w = 1.0 / x[:, 2] ** 2
    A = np.vstack([np.ones(len(x)), x[:, 0]]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    c = cov @ (A.T @ (w * x[:, 1]))
    c0e = float(np.sqrt(cov[0, 0]))
    print()
    print(f"fit T_1/T_2(N) = {c[0]:.6f} +- {c0e:.1e} + ({c[1]:.3g} +- {np.sqrt(cov[1, 1]):.2g}) / N;"
          f" N -> inf against the grid: z = {(c[0] - gr) / np.hypot(c0e, gre):+.2f}")
    print(f"wall time per run: median {np.median([r[6] for r in res]):.1f} s")


if __name__ == "__main__":
    sys.exit(main())
