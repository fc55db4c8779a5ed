"""Sweep speed with and without continuation (issue 17: the Fig. 2 sweep in under 15 s on 2 cores).

    python tests/benchmarks/sweep_speed.py                       # paper_fig2_sweep, 2 workers
    python tests/benchmarks/sweep_speed.py --sweep small_sweep --repeat 3

Each run is a fresh ``kinetic sweep SWEEP -o OUT --workers W --threads 1`` process in an empty
folder (kernels in the numba cache), once with continuation (the default) and once with
``--no-continuation`` (every point cold, as before), alternating.  Printed per mode: the median
wall time, the median CPU time of the process and its children (less sensitive to other jobs on
a shared machine), the grid solver's operator evaluations summed over the points, and the
largest difference between the two results in units of the cold run's reported ``*_error``
(points with an error below 1e-9, the elastic points, are compared to 1e-9 absolute).
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def run_once(sweep: str, folder: Path, workers: int, continuation: bool) -> dict:
    out = folder / ("cont.nc" if continuation else "cold.nc")
    cmd = [sys.executable, "-m", "kinetic", "sweep", sweep, "-o", str(out), "--workers",
           str(workers), "--threads", "1", "--no-progress"]
    if not continuation:
        cmd.append("--no-continuation")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "cpu": cpu, "path": out}


def compare(cold_path, cont_path) -> tuple[float, int, int]:
    from kinetic.dataset import open_dataset
    a, b = open_dataset(cold_path), open_dataset(cont_path)
    sel = (lambda ds: ds.sel({"method": "grid"})) if "method" in a.dims else (lambda ds: ds)
    a, b = sel(a), sel(b)
    worst = 0.0
    for v in ("temperature", "temperature_ratio", "a2", "a3"):
        if v not in a:
            continue
        diff = np.abs(a[v].values - b[v].values)
        err = np.maximum(a[f"{v}_error"].values, 1e-9)
        worst = max(worst, float(np.nanmax(diff / err)))
    return worst, int(a.iterations.values.sum()), int(b.iterations.values.sum())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sweep", default="paper_fig2_sweep")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")
    times: dict = {True: [], False: []}
    last: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            for cont in (True, False):
                folder = Path(tmp) / f"r{k}-{int(cont)}"
                folder.mkdir()
                r = run_once(args.sweep, folder, args.workers, cont)
                times[cont].append(r)
                last[cont] = r["path"]
                print(f"  run {k + 1}: {'continuation' if cont else 'cold        '} "
                      f"wall {r['wall']:6.1f} s, cpu {r['cpu']:6.1f} s", flush=True)
        worst, ev_cold, ev_cont = compare(last[False], last[True])
    print(f"sweep {args.sweep}, {args.workers} workers x 1 numba thread, {args.repeat} run(s) "
          f"per mode, machine: {os.cpu_count()} cores (shared: wall times are noisy)")
    for cont, evals in ((False, ev_cold), (True, ev_cont)):
        w = statistics.median(r["wall"] for r in times[cont])
        c = statistics.median(r["cpu"] for r in times[cont])
        print(f"  {'continuation' if cont else 'cold starts '}: median wall {w:6.1f} s, "
              f"median cpu {c:6.1f} s, operator evaluations {evals}")
    print(f"  largest |continuation - cold| / reported error: {worst:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
