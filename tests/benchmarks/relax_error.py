"""Benchmark: do the relaxation's error bars (kinetic.relax_error) cover its error?

    python tests/benchmarks/relax_error.py [--scenes=paper_default,elastic,haff,spheres_3d,three_species]
                                           [--presets=quick,draft,standard] [--reference=fine]

Scenes: paper_default and elastic_mass10 from T_i = (3, 0.2) to t = 30 (output every 0.25 to
t = 10, then every 1), and Haff's cooling of one species (d = 2, alpha = 0.8, undriven) from
T_b to t = 10 (every 0.25); on request also spheres_3d (d = 3) from T_i = (3, 0.2) and
three_species from T_i = (3, 0.2, 1) to t = 30.  For each preset the relaxation with its bars, against the
reference preset's (default fine, without bars; also against standard for coarser presets):
bar / |X - X_ref| per series, smallest and median over every output time and species, and the
cost: CPU seconds of the relaxation and of its companion (time.process_time; the BLAS runs
single-threaded), and for the driven scenes the companion's cost in steady solves of the same
preset (kinetic.methods.grid.solve).  The fine references take 1-5 CPU minutes each.
"""
import json
import sys
import time

import numpy as np

from kinetic.methods.grid import solve
from kinetic.relax_error import SERIES
from kinetic.relaxation import relax
from kinetic.scene import Scene, load_scene

TIMES = np.unique(np.concatenate([np.linspace(0, 10, 41), np.linspace(10, 30, 21)]))


def haff():
    return Scene.from_dict({
        "name": "haff_one", "system": {"dimension": 2}, "collisions": {"restitution": 0.8},
        "bath": {"recipe": "none", "temperature": 1.0},
        "species": [{"name": "s0", "mass": 1.0, "diameter": 1.0, "density": 0.5}]})


SCENES = {"paper_default": (lambda: load_scene("paper_default"), [3.0, 0.2], TIMES),
          "elastic": (lambda: load_scene("elastic_mass10"), [3.0, 0.2], TIMES),
          "haff": (haff, None, np.linspace(0, 10, 41)),
          "spheres_3d": (lambda: load_scene("spheres_3d"), [3.0, 0.2], TIMES),
          "three_species": (lambda: load_scene("three_species"), [3.0, 0.2, 1.0], TIMES)}


def run(scene, initial, times, preset, errors):
    t0 = time.process_time()
    ds = relax(scene, float(times[-1]), output_times=times, preset=preset, initial=initial,
               errors=errors)
    return ds, time.process_time() - t0


def ratios(ds, ref):
    out = {}
    for name in SERIES:
        if f"{name}_error" in ds and name in ref:
            err = np.abs(ds[name].values - ref[name].values)
            out[name] = (ds[f"{name}_error"].values / np.maximum(err, 1e-300)).ravel()
    return out


def main(argv):
    opts = dict(a[2:].split("=", 1) for a in argv if a.startswith("--") and "=" in a)
    scenes = opts.get("scenes", "paper_default,elastic,haff").split(",")
    presets = opts.get("presets", "quick,draft,standard").split(",")
    ref_name = opts.get("reference", "fine")
    relax(haff(), 0.5, preset="quick")                     # compile
    print("scene | preset | reference | bar/|error| min (median) per series | all: min, "
          "median | CPU s relaxation + companion | companion in steady solves")
    for sc in scenes:
        make, initial, times = SCENES[sc]
        s = make()
        ref, cpu_ref = run(s, initial, times, ref_name, False)
        runs = {p: run(s, initial, times, p, True) for p in presets}
        for p, (ds, cpu) in runs.items():
            info = json.loads(ds.attrs["error_companion"])
            steady = ""
            if s.bath.driven:
                solve(s, preset=p)
                c0 = time.process_time()
                solve(s, preset=p)
                steady = f"{info['cpu_time'] / (time.process_time() - c0):.1f}"
            refs = [(ref_name, ref)] + ([("standard", runs["standard"][0])]
                                        if p not in ("standard", ref_name) and "standard" in runs
                                        else [])
            for rn, r in refs:
                rr = ratios(ds, r)
                allr = np.concatenate(list(rr.values()))
                cols = ", ".join(f"{n} {v.min():.2f} ({np.median(v):.0f})" for n, v in rr.items())
                print(f"{sc} | {p} | {rn} | {cols} | {allr.min():.2f}, {np.median(allr):.0f} | "
                      f"{cpu - info['cpu_time']:.1f} + {info['cpu_time']:.1f} | {steady}")
        print(f"{sc}: reference {ref_name} {cpu_ref:.1f} s CPU")


if __name__ == "__main__":
    main(sys.argv[1:])
