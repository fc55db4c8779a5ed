"""Cell-size convergence of the thermal-wall scene's profiles (paper_wall_thermal, hard_sphere):
uniform height rows against rows adapted to the density (walled_driver ``rows = "adapted"``:
equal particle numbers per row, re-placed at every snapshot) at several row counts.

Printed per resolution: T_1/T_2 pooled over the bulk and at a few heights, n_1 and n_2 at those
heights, the density-maximum heights, the cell heights at the floor and in the bulk, the mean
simulated particles per cell, and the wall-clock time (row heights: the rows at the end of
the run).  Heights in box coordinates (the floor is
y = 0).  Same seed and same profile bins for every resolution.

    python tests/benchmarks/walls_cells.py [--quick] [--rows 14 28 57] [--uniform 57]

Timings depend on the machine (the development machine is a shared 2-core box).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")

import numpy as np  # noqa: E402

from kinetic.scene import load_scene  # noqa: E402
from dsmc_check.spatial import profiles as P  # noqa: E402
from dsmc_check.spatial.walled_driver import run_walled, walled_dataset  # noqa: E402

sys.path.insert(0, os.path.dirname(__file__))
from walls_paper import weighted_ratio  # noqa: E402

#: heights at which the profiles are printed, and the bulk over which T_1/T_2 is pooled
PROBE = (1.0, 3.0, 6.0)
BULK = (1.0, 8.0)


def _at(pr, key, y, i=None):
    k = int(np.searchsorted(pr["edges"], y, side="right") - 1)
    v = pr[key] if i is None else pr[key][i]
    e = pr[key + "_err"] if i is None else pr[key + "_err"][i]
    return v[k], e[k]


def one(scene, kw, rows, n_y):
    t = time.perf_counter()
    cs = scene.space.box[-1] / n_y
    res = run_walled(scene, cell_size=(1.0, cs), rows=rows, **kw)
    res["_masses"] = scene.masses
    wall = time.perf_counter() - t
    ds = walled_dataset(scene, res)
    pr = res["profiles"]
    r, e = weighted_ratio(res, *BULK)
    cells = res["cells"]
    cols = [f"{rows} {int(cells[-1])}", f"{r:.3f} +- {e:.3f}"]
    for y in PROBE:
        v, ve = _at(pr, "ratio", y)
        cols.append(f"{v:.3f} +- {ve:.3f}")
    for y in PROBE:
        vals = [_at(pr, "density", y, i) for i in (0, 1)]
        cols.append(" / ".join(f"{v:.4f} +- {ve:.4f}" for v, ve in vals))
    h, he = ds["density_max_height"].values, ds["density_max_height_err"].values
    cols.append(" / ".join(f"{a:.3f} +- {b:.3f}" for a, b in zip(h, he)))
    w = np.diff(res["row_edges"])
    cols.append(f"{w[0]:.3f} / {w[int(np.searchsorted(res['row_edges'], 3.0)) - 1]:.3f}")
    cols.append(f"{int(res['n_sim'].sum()) / np.prod(cells):.1f}")
    cols.append(f"{wall:.0f}")
    print("| " + " | ".join(cols) + " |", flush=True)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rows", type=int, nargs="*", default=[14, 28, 57])
    ap.add_argument("--uniform", type=int, nargs="*", default=[57])
    ap.add_argument("--particles", type=int, default=None)
    ap.add_argument("--time", type=float, default=None)
    a = ap.parse_args(argv)
    kw = dict(particles=a.particles or (1000 if a.quick else 4000),
              time=a.time or (40.0 if a.quick else 150.0), burn_in=30.0 if a.quick else 50.0,
              dt=0.01, bins=16, bin_ratio=6.0, seed=11)
    scene = load_scene("paper_wall_thermal")
    print(f"## paper_wall_thermal (T_w = 20, alpha = 0.6, m = 0.5 / 2), hard_sphere, "
          f"{kw['particles']} simulated particles, dt = {kw['dt']}, time {kw['time']} after "
          f"{kw['burn_in']}, 14 columns; T_1/T_2 pooled over y in {BULK}")
    head = ["rows", "T_1/T_2 bulk"] + [f"T_1/T_2 (y={y:g})" for y in PROBE] + \
        [f"n_1 / n_2 (y={y:g})" for y in PROBE] + ["y_max n_1 / n_2", "row height floor / y=3",
                                                   "per cell", "wall s"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for n_y in a.uniform:
        one(scene, kw, "uniform", n_y)
    for n_y in a.rows:
        one(scene, kw, "adapted", n_y)


if __name__ == "__main__":
    main()
