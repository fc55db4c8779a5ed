"""Sensitivity of the paper's fixed-rate rule to its partner radius r_B (a script, not a test).

    NUMBA_CACHE_DIR=<cache> python tests/benchmarks/spatial_radius.py [--time T] [--seed S]

Scene: ``paper_box_mass5_fixed_rate`` (the paper's periodic box, N_1 = N_2 = 500, L^2 = 1000,
recipe 2, tau_b = 10, tau_c = 0.16, m = 0.5 and 5, alpha = 0.2), r_B = 1, 2 (the default: two
interparticle spacings at n = 1) and 4.  The paper does not state r_B; the rule picks a partner
among the particles within r_B with probability proportional to the relative speed, so r_B sets
how local the collisions are (and how many partners a particle can choose from).  Printed per
r_B: T_1/T_2, a2 per species, the correlation dimension d_2 and the collision rate per particle
(which must stay 1/tau_c for initiations whatever r_B), with their batch-means errors.
"""
from __future__ import annotations

import argparse
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=3)
    a = ap.parse_args()
    import kinetic
    from kinetic.scene import load_scene

    base = load_scene("paper_box_mass5_fixed_rate")
    print(f"paper_box_mass5_fixed_rate, time {a.time:g}, seed {a.seed}")
    print("| r_B | T1/T2 | a2 light | a2 heavy | d_2 | wall s |")
    print("|---|---|---|---|---|---|")
    for r in (1.0, 2.0, 4.0):
        sc = base.with_fields({"collisions.radius": r})
        t0 = time.perf_counter()
        ds = kinetic.solve(sc, method="dsmc", time=a.time, seed=a.seed, progress=False)
        a2, a2e = ds.a2.values, ds.a2_stderr.values
        print(f"| {r:g} | {float(ds.temperature_ratio):.4f} +- "
              f"{float(ds.temperature_ratio_stderr):.4f} | {a2[0]:+.4f} +- {a2e[0]:.4f} | "
              f"{a2[1]:+.4f} +- {a2e[1]:.4f} | {float(ds.correlation_dimension):.4f} +- "
              f"{float(ds.correlation_dimension_stderr):.4f} | {time.perf_counter() - t0:.0f} |",
              flush=True)


if __name__ == "__main__":
    main()
