"""The paper's fixed-rate rule against the hard-sphere rule on the same homogeneous scene.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_rules.py

Homogeneous DSMC (dsmc_check.homogeneous: hard spheres; dsmc_check.fixed_rate: the paper's rule,
partner among all particles) on the paper's parameters (m = 0.5 and 5, recipe 2, tau_b = 10,
tau_c = 0.16) at alpha = 0.2, 0.5, 0.8, 1.0.  The fixed-rate rule is run with tau_c = 0.16 (each
particle *initiates* at 1/tau_c, so takes part in collisions at 2/tau_c) and with 2 tau_c = 0.32
(the same mean collision frequency per particle as the hard spheres).
"""
from __future__ import annotations

import sys


def main(particles=10_000, t_mft=1500):
    from dsmc_check import fixed_rate as FR
    from dsmc_check.homogeneous import run as hrun
    from kinetic.scene import load_scene

    base = load_scene("paper_default")
    tau = base.mean_free_time()
    print("| alpha | rule | T1/T2 | a2 light | a2 heavy | collisions per particle per time |")
    print("|---|---|---|---|---|---|")
    for alpha in (0.2, 0.5, 0.8, 1.0):
        sc = base.with_field("alpha", alpha)
        runs = [("hard_sphere", hrun(sc, particles=particles, time=t_mft * tau, seed=5))]
        for tc in (tau, 2 * tau):
            runs.append((f"fixed_rate tau_c={tc:.2f}",
                         FR.run(sc, particles=particles, time=t_mft * tau, seed=5,
                                collision_time=tc)))
        for label, ds in runs:
            a2, a2e = ds.a2.values, ds.a2_stderr.values
            freq = ds["collision_frequency"].values.round(2) if "collision_frequency" in ds \
                else f"{2 * ds.attrs['collisions_used'] / (ds.attrs['particles'] * (ds.attrs['time_simulated'] - ds.attrs['equilibration_time'])):.2f} (mean)"
            print(f"| {alpha} | {label} | {float(ds.temperature_ratio):.4f} +- "
                  f"{float(ds.temperature_ratio_stderr):.4f} | {a2[0]:+.4f} +- {a2e[0]:.4f} | "
                  f"{a2[1]:+.4f} +- {a2e[1]:.4f} | {freq} |", flush=True)


if __name__ == "__main__":
    main()
