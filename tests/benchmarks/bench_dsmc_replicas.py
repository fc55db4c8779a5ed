"""Benchmark (a script, not a test): time to a given error bar with 1 and 2 DSMC replicas.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/bench_dsmc_replicas.py \
        [--scene paper_default] [--particles 50000] [--time-mft 2000] [--repeats 3]

For R = 1 and R = 2 replicas (threads), ``repeats`` runs of the same length with different
seeds: median wall time, rms reported standard error of T_1/T_2, per-core throughput.  The time
to reach the error bar ``eps`` scales as ``wall * (stderr / eps)^2``; the speed-up of R = 2 is

    speed-up = (wall_1 stderr_1^2) / (wall_2 stderr_2^2)

(printed with the measured errors, and with the ideal ``stderr_1^2 / stderr_2^2 = 2`` of twice
the samples, which is less noisy).  The goal of issue 17 is a speed-up of at least 1.8 on
2 cores; the wall times include the analysis and the dataset build (serial).
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def measure(scene, particles, t, replicas, seeds):
    from dsmc_check import homogeneous as H

    walls, errs, rates, cpu = [], [], [], []
    for s in seeds:
        w0 = time.perf_counter()
        ds = H.run(scene, particles=particles, time=t, seed=s, progress=False,
                   replicas=replicas)
        walls.append(time.perf_counter() - w0)
        errs.append(float(ds["temperature_ratio_stderr"]))
        rc = json.loads(ds.attrs["cpu_seconds_per_replica"])
        rates.append(float(ds.attrs["collisions"]) / sum(rc))
        cpu.append(max(rc))
    return (float(np.median(walls)), float(np.sqrt(np.mean(np.square(errs)))),
            float(np.median(rates)), walls, float(np.median(cpu)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="paper_default")
    ap.add_argument("--particles", type=int, default=50_000)
    ap.add_argument("--time-mft", type=float, default=2000.0)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    from dsmc_check import homogeneous as H
    from dsmc_check.replicas import cpu_count
    from kinetic.scene import load_scene

    scene = load_scene(a.scene)
    t = a.time_mft * scene.mean_free_time()
    for r in (1, 2):  # warm the kernels and the imports of both paths
        H.run(scene, particles=500, time=2 * scene.mean_free_time(), progress=False, replicas=r)
    print(f"scene {a.scene}, {a.particles} particles per replica, time {t:.4g} "
          f"({a.time_mft:g} tau_c), {a.repeats} seeds each; cores {cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f}")
    res = {}
    for r in (1, 2):
        res[r] = measure(scene, a.particles, t, r, range(100 * r, 100 * r + a.repeats))
        w, e, rate, walls, c = res[r]
        print(f"R = {r}: wall median {w:.2f} s (runs {', '.join(f'{x:.2f}' for x in walls)}), "
              f"sampling CPU time of the slowest replica {c:.2f} s, stderr(T1/T2) rms {e:.3g}, "
              f"throughput per CPU second {rate:.3g} collisions/s")
    (w1, e1, *_), (w2, e2, *_) = res[1], res[2]
    c1, c2 = res[1][4], res[2][4]
    print(f"CPU-bound estimate (wall = CPU time of the slowest replica): speed-up "
          f"{2 * c1 / c2:.2f}")
    print(f"time to the error bar of one replica: R=1 {w1:.2f} s, R=2 {w2 * (e2 / e1) ** 2:.2f} s"
          f" (measured errors) -> speed-up {w1 * e1 ** 2 / (w2 * e2 ** 2):.2f}; with the ideal "
          f"error ratio (twice the samples) {2 * w1 / w2:.2f}; error ratio e1/e2 = {e1 / e2:.2f} "
          f"(ideal {2 ** 0.5:.2f})")


if __name__ == "__main__":
    main()
