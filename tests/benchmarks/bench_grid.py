"""Speed of the grid solver: standard preset on the default scene (and others).

Each timing is a fresh subprocess (so the numba cache state is controlled): the first run of a
cold cache measures compilation, later runs the warm start; the solve itself is timed inside the
process (``wall_time`` of the dataset), separately from import and compilation. Reports medians
of several runs with 1 and 2 numba threads, and the operator-evaluation count.

    python tests/benchmarks/bench_grid.py [--runs 5] [--scene paper_default] [--preset standard]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from kinetic.scene import load_scene
from kinetic.methods.grid import solve
t1 = time.perf_counter()
ds = solve(load_scene(sys.argv[1]), preset=sys.argv[2])
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_call": t2 - t1, "solve": float(ds.wall_time),
                  "calls": int(ds.iterations), "ratio": float(ds.get("temperature_ratio", float("nan")))}))
"""


def child(scene, preset, threads, cache):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", CHILD, scene, preset], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--scene", default="paper_default")
    ap.add_argument("--preset", default="standard")
    args = ap.parse_args()
    cache = tempfile.mkdtemp(prefix="kinetic-bench-cache-")
    try:
        cold = child(args.scene, args.preset, 1, cache)
        print(f"cold numba cache: import {cold['import']:.2f} s, first solve incl. compilation "
              f"{cold['first_call']:.2f} s (solve itself {cold['solve']:.2f} s)")
        warm = child(args.scene, args.preset, 1, cache)
        print(f"warm numba cache: import {warm['import']:.2f} s, first solve incl. loading "
              f"{warm['first_call']:.2f} s (solve itself {warm['solve']:.2f} s)")
        for threads in (1, 2):
            runs = [child(args.scene, args.preset, threads, cache) for _ in range(args.runs)]
            sol = [r["solve"] for r in runs]
            print(f"{args.scene} / {args.preset}, {threads} numba thread(s): solve median "
                  f"{statistics.median(sol):.3f} s (min {min(sol):.3f}, max {max(sol):.3f}, "
                  f"{len(sol)} runs), operator evaluations {runs[0]['calls']}, "
                  f"T_1/T_2 = {runs[0]['ratio']:.7f}")
    finally:
        shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
