"""Speed of the spatial DSMC engine (a script, not a test): particle-steps/s, collisions/s.

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/spatial_speed.py [--max-n 1e6]

Engine steps only (flight with the exact bath, cell sort, hard_sphere collisions; no sampling),
periodic box at kinetic density 1 (L chosen for N real particles ... simulated N, 10 per cell,
cells of one mean free path), alpha = 0.5, recipe 2 with tau_b = 1, m = 0.5 and 5, dt = 0.1 tau_c.
Each N is timed with 1 thread and with the machine's numba threads; medians of 3 repeats.
The development machine is shared (2 cores, other jobs running): CPU-time-bound numbers.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from spatial_common import box_scene  # noqa: E402


def bench(n, threads, steps):
    from dsmc_check.spatial.driver import build_engine, resolve

    # box holding n/10 cells of one mean free path at total kinetic density 1
    sc0 = box_scene(0.5, 1.0, box=10.0)
    lam = resolve(sc0).mfp
    side = math.sqrt(n / 10.0) * lam
    real = max(2, int(round(side * side / 2)))
    sc = box_scene(0.5, 1.0, box=side, numbers=(real, real), dsmc={"cell_size": lam})
    s = resolve(sc, particles=n, time=1.0, seed=1)
    eng = build_engine(sc, s, np.ones(2))
    eng.threads = threads
    keys = np.arange(1, 2 * steps + 2, dtype=np.uint64) * np.uint64(0x9E3779B97F4A7C15)
    eng.advance(2, keys)                      # compile / warm
    out = []
    for _ in range(3):
        eng.reset_accumulators()
        t0 = time.perf_counter()
        c0 = time.process_time()
        eng.advance(steps, keys)
        out.append((time.perf_counter() - t0, time.process_time() - c0,
                    int(eng.n_coll.sum())))
    wall = float(np.median([o[0] for o in out]))
    cpu = float(np.median([o[1] for o in out]))
    coll = float(np.median([o[2] for o in out]))
    return s.particles, wall, cpu, coll


def main(max_n=1e5):
    nt = numba.config.NUMBA_NUM_THREADS
    print(f"numba threads available: {nt}; load average {open('/proc/loadavg').read().split()[:3]}")
    print("| N | threads | steps | wall s | particle-steps/s | per core (CPU time) | "
          "collisions/s | speed-up |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (1e3, 1e4, 1e5, 1e6):
        if n > max_n:
            break
        steps = int(max(50, min(2000, 2e7 / n)))
        base = None
        for th in sorted({1, nt}):
            npart, wall, cpu, coll = bench(int(n), th, steps)
            rate = npart * steps / wall
            base = rate if th == 1 else base
            print(f"| {npart} | {th} | {steps} | {wall:.3f} | {rate:.3g} | "
                  f"{npart * steps / cpu:.3g} | {coll / wall:.3g} | {rate / base:.2f} |",
                  flush=True)


if __name__ == "__main__":
    mx = 1e5
    if "--max-n" in sys.argv:
        mx = float(sys.argv[sys.argv.index("--max-n") + 1])
    main(mx)
