"""Time-step bias of the spatial DSMC (a script, not a test): T_1/T_2 and a2 against dt.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_time_step.py [--quick]

The Strang step F(dt/2) C(dt) F(dt/2) (engine.py) has an O(dt^2) splitting error; the collision
selection itself has none (per-cell uniformisation).  Reference: the homogeneous DSMC
(continuous time, no step) on the same kinetic densities.  Scenes: a strongly bathed, weakly
inelastic small box (alpha = 0.9, tau_b = 1, m = 0.5 and 5) and a strongly inelastic one
(alpha = 0.2, tau_b = 1).  Prints one row per dt with the difference from the reference in
units of the combined standard error.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from spatial_common import box_scene, homogeneous_twin  # noqa: E402


def main(quick=False):
    from dsmc_check.homogeneous import run as hrun
    from dsmc_check.spatial import run

    n_sim = 4000 if quick else 8000
    t_mft = 150 if quick else 300
    for alpha in (0.9, 0.2):
        sc0 = box_scene(alpha, 1.0)
        tau = sc0.mean_free_time()
        h = hrun(homogeneous_twin(sc0), particles=20_000, time=1000 * tau, seed=1)
        print(f"\nalpha = {alpha}, tau_b = 1, tau_c = {tau:.4f}; homogeneous DSMC: T1/T2 = "
              f"{float(h.temperature_ratio):.5f} +- {float(h.temperature_ratio_stderr):.5f}, "
              f"a2 = {h.a2.values.round(5)} +- {h.a2_stderr.values.round(5)}")
        print("| dt/tau_c | T1/T2 | rel. diff | z | a2 light | z | a2 heavy | z | wall s |")
        print("|---|---|---|---|---|---|---|---|---|")
        for f in ((0.4, 0.2, 0.1) if quick else (0.4, 0.2, 0.1, 0.05)):
            sc = box_scene(alpha, 1.0, dsmc={"time_step": f * tau})
            t0 = time.perf_counter()
            ds = run(sc, particles=n_sim, time=t_mft * tau, seed=2)
            w = time.perf_counter() - t0
            r, re = float(ds.temperature_ratio), float(ds.temperature_ratio_stderr)
            hr, hre = float(h.temperature_ratio), float(h.temperature_ratio_stderr)
            z = (r - hr) / np.hypot(re, hre)
            a2, a2e = ds.a2.values, ds.a2_stderr.values
            za = (a2 - h.a2.values) / np.hypot(a2e, h.a2_stderr.values)
            print(f"| {f} | {r:.5f} +- {re:.5f} | {100 * (r / hr - 1):+.3f} % | {z:+.2f} | "
                  f"{a2[0]:+.5f} +- {a2e[0]:.5f} | {za[0]:+.2f} | {a2[1]:+.5f} +- {a2e[1]:.5f} "
                  f"| {za[1]:+.2f} | {w:.0f} |", flush=True)


if __name__ == "__main__":
    main("--quick" in sys.argv)
