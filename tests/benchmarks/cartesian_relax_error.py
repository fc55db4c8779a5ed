"""Benchmark: do the Cartesian relaxation's error bars (kinetic.anisotropic_relax_error) cover
its error, and what does the companion cost?

    NUMBA_NUM_THREADS=1 python tests/benchmarks/cartesian_relax_error.py [--scenes=readme,bath,drift]
                                                    [--points=28] [--time=3]

Scenes (paper_default, t = 0 to 3, 31 output times): ``readme`` the README example's start
T_i,k = (0.2, 0.1), (0.4, 0.2); ``bath`` the anisotropic bath T_b = (1.5, 0.5) from
T_i,k = (0.3, 0.15), (0.6, 0.3); ``drift`` the README start with drifts (0.1, -0.05),
(0, 0.02).  For each: the quick preset with its bars against a reference of ``points`` points
per axis at quick's quadrature and rtol 1e-6 (atol 1e-8): bar / |X - X_ref| per series, the
smallest and the median over every output time, species and axis (series that are zero in
both, the drifts of a drift-free start, are reported as such), and the cost: CPU seconds of
the relaxation and of its companion (time.process_time).
"""
import json
import sys
import time
from dataclasses import replace

import numpy as np

from kinetic import anisotropic_relax as ar
from kinetic.anisotropic_relax_error import SERIES
from kinetic.scene import load_scene

README = [[0.2, 0.1], [0.4, 0.2]]
SCENES = {"readme": {"initial.axis_temperatures": README},
          "bath": {"bath.temperature": [1.5, 0.5],
                   "initial.axis_temperatures": [[0.3, 0.15], [0.6, 0.3]]},
          "drift": {"initial.axis_temperatures": README,
                    "initial.drift": [[0.1, -0.05], [0.0, 0.02]]}}


def scene(name):
    return load_scene("paper_default").with_fields(SCENES[name])


def reference_preset(points):
    return replace(ar.PRESETS["quick"], points=points, rtol=1e-6, atol=1e-8)


def coverage(ds, ref):
    """name -> (smallest, median bar / |error|, largest |error|), None where the series is
    below 1e-12 in both runs (the drifts of a drift-free start, zero by symmetry)."""
    out = {}
    for name in SERIES:
        if f"{name}_error" not in ds:
            continue
        err = np.abs(ds[name].values - ref[name].values).ravel()
        bar = ds[f"{name}_error"].values.ravel()
        if max(np.max(np.abs(ref[name].values)), np.max(np.abs(ds[name].values))) < 1e-12:
            out[name] = None
            continue
        q = bar / np.maximum(err, 1e-300)
        out[name] = (float(q.min()), float(np.median(q)), float(err.max()))
    return out


def main(argv):
    opts = dict(a[2:].split("=", 1) for a in argv if a.startswith("--") and "=" in a)
    names = opts.get("scenes", ",".join(SCENES)).split(",")
    points, t_end = int(opts.get("points", 28)), float(opts.get("time", 3.0))
    times = np.linspace(0.0, t_end, 31)
    for name in names:
        sc = scene(name)
        c0 = time.process_time()
        ds = ar.relax(sc, t_end, output_times=times, preset="quick", errors=True)
        cpu = time.process_time() - c0
        c0 = time.process_time()
        ref = ar.relax(sc, t_end, output_times=times, preset=reference_preset(points))
        cpu_ref = time.process_time() - c0
        info = json.loads(ds.attrs["error_companion"])
        main_cpu = json.loads(ds.attrs["relax_stats"])["cpu_time"]
        print(f"{name}: status {int(ds.status)}, reference {int(ref.status)} ({points} points,"
              f" {cpu_ref:.1f} s); relaxation {main_cpu:.1f} s, companion {info['points']} "
              f"points {info['cpu_time']:.1f} s = {info['cpu_fraction']:.2f} of it (total "
              f"{cpu:.1f} s)")
        for series, row in coverage(ds, ref).items():
            if row is None:
                print(f"  {series:20s} zero in both runs")
            else:
                print(f"  {series:20s} bar/|error| min {row[0]:8.3g}  median {row[1]:8.3g}"
                      f"  (largest |error| {row[2]:.2e})")


if __name__ == "__main__":
    main(sys.argv[1:])
