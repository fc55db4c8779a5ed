"""Clustering against tau_b on the paper's Fig. 9 series (a script, not a test).

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_clustering.py [--quick] [--rule fixed_rate]

The paper's periodic box (built-in scene paper_box_mass5: N_1 = N_2 = 500, L^2 = 1000,
m = 0.5 and 5, alpha = 0.2, recipe 2, tau_c = 0.16) for tau_b = 1, 3, 10, 30, 100, at a reduced
resolution that fits the shared development machine (stated in the output: simulated particles,
cells, dt).  Prints T_1/T_2, a2, the correlation dimension d_2 over the stated range, the
density contrast of the time-averaged field and of the last snapshot, and S(k) at the smallest k.
"""
from __future__ import annotations

import sys
import time


def main(quick=False, rule="hard_sphere"):
    from dsmc_check.spatial import run
    from kinetic.scene import load_scene

    name = "paper_box_mass5" if rule == "hard_sphere" else "paper_box_mass5_fixed_rate"
    base = load_scene(name)
    n_sim = 10_000 if quick else 20_000
    taus = (1, 10, 100) if quick else (1, 3, 10, 30, 100)
    print(f"scene {name}; simulated particles {n_sim}")
    print("| tau_b | time | T1/T2 | a2 light | a2 heavy | d2 | density contrast (avg, snapshot) |"
          " S(k_min) light, heavy | cells | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for tb in taus:
        sc = base.with_fields({"tau_b": tb, "dsmc.cell_size": 1.0})
        t_total = max(200.0, 5.0 * tb) if not quick else max(100.0, 3.0 * tb)
        t0 = time.perf_counter()
        ds = run(sc, particles=n_sim, time=t_total, seed=7)
        w = time.perf_counter() - t0
        a2, a2e = ds.a2.values, ds.a2_stderr.values
        snap = ds.density_contrast_snapshot.values[-1]
        sk = ds.structure_factor.values[:, 0]
        print(f"| {tb} | {t_total:g} | {float(ds.temperature_ratio):.4f} +- "
              f"{float(ds.temperature_ratio_stderr):.4f} | {a2[0]:+.4f} +- {a2e[0]:.4f} | "
              f"{a2[1]:+.4f} +- {a2e[1]:.4f} | {float(ds.correlation_dimension):.4f} +- "
              f"{float(ds.correlation_dimension_stderr):.4f} | "
              f"{ds.density_contrast.values.round(3)}, {snap.round(3)} | {sk.round(2)} | "
              f"{ds.attrs['cells']} | {w:.0f} |", flush=True)


if __name__ == "__main__":
    r = sys.argv[sys.argv.index("--rule") + 1] if "--rule" in sys.argv else "hard_sphere"
    main("--quick" in sys.argv, r)
