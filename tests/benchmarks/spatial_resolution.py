"""Resolution study of the spatial DSMC (a script, not a test): T_1/T_2, a2, d_2 against the
cell size, the simulated particles per cell and the time step.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_resolution.py [--quick]
    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_resolution.py --per-cell

Scene: the paper's box parameters in a smaller box (L = 10, N_1 = N_2 = 50 real particles,
density n = 1 and hard-disk mean free time tau_c = 0.16 at T_b, recipe 2, tau_b = 10,
m = 0.5 and 5, alpha = 0.2: the paper's strongest inelasticity, where an earlier independent
implementation saw 15-50 % changes with the cell size).  Rows: cell size in mean free paths
lambda at fixed simulated N (so particles per cell change too), particles per cell at cell =
lambda, and dt at the default cell.  The defaults of dsmc_check.spatial.driver are marked.

``--per-cell`` separates the two numbers that a cell-size row changes together: 8000 and 32000
simulated particles, each with cells of 0.6, 2 and 6 lambda (time 150, seed 7), against the grid
solver on the homogeneous twin (standard preset).  The bias follows the simulated particles per
cell, not their total number: a finite-population (propagation of chaos) effect of the cells.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from spatial_common import box_scene  # noqa: E402


def row(label, sc, n_sim, t_total, seed=3):
    from dsmc_check.spatial import run

    t0 = time.perf_counter()
    ds = run(sc, particles=n_sim, time=t_total, seed=seed)
    w = time.perf_counter() - t0
    a2, a2e = ds.a2.values, ds.a2_stderr.values
    print(f"| {label} | {ds.attrs['particles']} | {ds.attrs['particles_per_cell']:.1f} | "
          f"{float(ds.temperature_ratio):.4f} +- {float(ds.temperature_ratio_stderr):.4f} | "
          f"{ds.temperature.values[0]:.4f} +- {ds.temperature_stderr.values[0]:.4f} | "
          f"{a2[0]:+.4f} +- {a2e[0]:.4f} | {a2[1]:+.4f} +- {a2e[1]:.4f} | "
          f"{float(ds.correlation_dimension):.4f} +- {float(ds.correlation_dimension_stderr):.4f}"
          f" | {w:.0f} |", flush=True)


def main(quick=False):
    from dsmc_check.spatial.driver import resolve

    base = box_scene(0.2, 0.1, collision_time=0.16)
    s0 = resolve(base)
    lam, tau = s0.mfp, s0.tau
    t_total = 150.0 if quick else 300.0            # 15-30 tau_b
    n_ref = int(10 * (10.0 / lam) ** 2)           # 10 per cell at cell = lambda
    print(f"lambda = {lam:.4f}, tau_c = {tau:.4f}, time = {t_total} ({t_total / tau:.0f} tau_c)")
    print("| setting | N_sim | per cell | T1/T2 | T1 | a2 light | a2 heavy | d2 | wall s |")
    print("|---|---|---|---|---|---|---|---|---|")
    cells = (4.0, 2.0, 1.0) if quick else (4.0, 2.0, 1.0, 0.5)
    for c in cells:
        sc = box_scene(0.2, 0.1, collision_time=0.16, dsmc={"cell_size": c * lam})
        row(f"cell {c} lambda{' (default)' if c == 1.0 else ''}", sc, n_ref, t_total)
    for ppc in ((2.5, 20.0) if quick else (2.5, 5.0, 20.0)):
        sc = box_scene(0.2, 0.1, collision_time=0.16, dsmc={"cell_size": lam})
        row(f"{ppc} per cell at cell lambda", sc, int(n_ref * ppc / 10), t_total)
    for f in ((0.2, 0.05) if quick else (0.2, 0.05)):
        sc = box_scene(0.2, 0.1, collision_time=0.16, dsmc={"time_step": f * tau})
        row(f"dt {f} tau_c", sc, n_ref, t_total)


def per_cell():
    import kinetic
    from dsmc_check.spatial.driver import resolve
    from spatial_common import homogeneous_twin

    base = box_scene(0.2, 0.1, collision_time=0.16)
    lam = resolve(base).mfp
    g = kinetic.solve(homogeneous_twin(base), method="grid", preset="standard", progress=False)
    t1, t2, a2 = (float(g.temperature[0]), float(g.temperature[1]), float(g.a2[0]))
    print(f"grid (homogeneous twin, standard): T1 = {t1:.5f}, T2 = {t2:.5f}, a2 light = {a2:.4f}")
    print("| N_sim | cell / lambda | per cell | T1 bias | T2 bias | T1/T2 bias | a2 light bias |")
    print("|---|---|---|---|---|---|---|")
    from dsmc_check.spatial import run
    for n in (8000, 32000):
        for c in (0.6, 2.0, 6.0):
            if n == 32000 and c == 0.6:
                continue
            sc = box_scene(0.2, 0.1, collision_time=0.16, dsmc={"cell_size": c * lam})
            ds = run(sc, particles=n, time=150.0, seed=7)
            T, Te = ds.temperature.values, ds.temperature_stderr.values
            r, re = float(ds.temperature_ratio), float(ds.temperature_ratio_stderr)
            b, be = float(ds.a2[0]), float(ds.a2_stderr[0])
            print(f"| {n} | {c:g} | {ds.attrs['particles_per_cell']:.1f} | "
                  f"{100 * (T[0] / t1 - 1):+.2f} ± {100 * Te[0] / t1:.2f} % | "
                  f"{100 * (T[1] / t2 - 1):+.2f} ± {100 * Te[1] / t2:.2f} % | "
                  f"{100 * (r / (t1 / t2) - 1):+.2f} ± {100 * re / (t1 / t2):.2f} % | "
                  f"{100 * (b / a2 - 1):+.1f} ± {100 * be / a2:.1f} % |", flush=True)


if __name__ == "__main__":
    if "--per-cell" in sys.argv:
        per_cell()
    else:
        main("--quick" in sys.argv)
