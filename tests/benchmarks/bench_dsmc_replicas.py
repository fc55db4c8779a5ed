"""Benchmark (a script, not a test): time to a given error bar with 1 and 2 DSMC replicas.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/bench_dsmc_replicas.py \
        [--scene paper_default] [--particles 50000] [--time-mft 2000] [--repeats 3]

For R = 1 and R = 2 replicas (threads), ``repeats`` runs of the same length with different
seeds, interleaved (R = 1, R = 2, R = 1, ...) so that a change of the machine's load hits both:
median wall time, rms reported standard error of T_1/T_2, the seeds' scatter, per-core
throughput.  The time
to reach the error bar ``eps`` scales as ``wall * (stderr / eps)^2``; the speed-up of R = 2 is

    speed-up = (wall_1 stderr_1^2) / (wall_2 stderr_2^2)

(printed with the measured errors and a bootstrap interval over the seeds, with the ideal
``stderr_1^2 / stderr_2^2 = 2`` of twice the samples, and with the seeds' scatter in place of
the reported errors).  The goal of issue 17 is a speed-up of at least 1.8 on
2 cores; the wall times include the analysis and the dataset build (serial).
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def one_run(H, scene, particles, t, replicas, seed):
    """(wall s, reported stderr of T1/T2, T1/T2, collisions per CPU second, slowest CPU s)."""
    w0 = time.perf_counter()
    ds = H.run(scene, particles=particles, time=t, seed=seed, progress=False, replicas=replicas)
    wall = time.perf_counter() - w0
    rc = json.loads(ds.attrs["cpu_seconds_per_replica"])
    return (wall, float(ds["temperature_ratio_stderr"]), float(ds["temperature_ratio"]),
            float(ds.attrs["collisions"]) / sum(rc), max(rc))


def speed_up(w1, e1, w2, e2):
    """Time-to-error-bar ratio ``(wall_1 e_1^2) / (wall_2 e_2^2)`` from medians of the walls and
    the mean squared errors (the time to reach ``eps`` is ``wall e^2 / eps^2``)."""
    return (np.median(w1) * np.mean(np.square(e1))) / (np.median(w2) * np.mean(np.square(e2)))


def bootstrap(w1, e1, w2, e2, n=4000, seed=1):
    """16th and 84th percentiles of :func:`speed_up` over seeds resampled with replacement."""
    rng = np.random.default_rng(seed)
    k = len(w1)
    out = []
    for _ in range(n):
        i, j = rng.integers(0, k, k), rng.integers(0, k, k)
        out.append(speed_up(w1[i], e1[i], w2[j], e2[j]))
    return np.percentile(out, [16, 84])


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
          f"({a.time_mft:g} tau_c), {a.repeats} seeds each, R = 1 and 2 interleaved; cores "
          f"{cpu_count()}, load average {os.getloadavg()[0]:.1f}")
    res = {1: [], 2: []}
    for k in range(a.repeats):
        for r in (1, 2):
            res[r].append(one_run(H, scene, a.particles, t, r, 100 * r + k))
    arr = {r: np.array(v) for r, v in res.items()}
    for r in (1, 2):
        x = arr[r]
        print(f"R = {r}: wall median {np.median(x[:, 0]):.2f} s (min {x[:, 0].min():.2f}, max "
              f"{x[:, 0].max():.2f}), slowest replica's CPU {np.median(x[:, 4]):.2f} s, "
              f"reported stderr(T1/T2) rms {np.sqrt(np.mean(x[:, 1] ** 2)):.3g}, seed scatter "
              f"of T1/T2 {np.std(x[:, 2], ddof=1):.3g}, collisions per CPU second "
              f"{np.median(x[:, 3]):.3g}")
    w1, e1, v1 = arr[1][:, 0], arr[1][:, 1], arr[1][:, 2]
    w2, e2, v2 = arr[2][:, 0], arr[2][:, 1], arr[2][:, 2]
    lo, hi = bootstrap(w1, e1, w2, e2)
    print(f"CPU-bound estimate (wall = CPU time of the slowest replica): speed-up "
          f"{2 * np.median(arr[1][:, 4]) / np.median(arr[2][:, 4]):.2f}")
    print(f"time to a given reported error bar, 2 replicas against 1: speed-up "
          f"{speed_up(w1, e1, w2, e2):.2f} (bootstrap over seeds, 16-84 %: {lo:.2f}-{hi:.2f}); "
          f"with the ideal error ratio (twice the samples) {2 * np.median(w1) / np.median(w2):.2f};"
          f" reported error ratio e1/e2 = {np.sqrt(np.mean(e1 ** 2) / np.mean(e2 ** 2)):.3f} "
          f"(ideal {2 ** 0.5:.3f})")
    s1, s2 = np.std(v1, ddof=1), np.std(v2, ddof=1)
    print(f"with the seed scatter as the error: speed-up "
          f"{np.median(w1) * s1 ** 2 / (np.median(w2) * s2 ** 2):.2f} (scatter ratio "
          f"{s1 / s2:.3f}; scatter / reported error: R=1 {s1 / np.sqrt(np.mean(e1 ** 2)):.2f}, "
          f"R=2 {s2 / np.sqrt(np.mean(e2 ** 2)):.2f})")


if __name__ == "__main__":
    main()
