"""Cost of the fine preset against standard in 3-D, and the accuracy of fine's 3-D quadrature
(a script; issue 17's goal: fine at most 6x standard).

    NUMBA_NUM_THREADS=1 NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/fine_cost_3d.py
        [--repeats 3] [--scenes NAME,...] [--held-out NAME,...] [--no-accuracy]
        [--fine-3d PARTNER,ANGLES,IMPACT,AZIMUTHS] [--json OUT.json]

Cost, in one warm process (one numba thread unless NUMBA_NUM_THREADS says otherwise): for every
3-D built-in scene (``kinetic scenes``) and the 3-D mixture of issue 17's table (``mix3d``: masses
1 and 4, diameters 1 and 2, restitution matrix [[0.9, 0.8], [0.8, 0.7]], recipe 2, beta = 0.1),
the ``standard`` and ``fine`` presets and, with ``--fine-3d``, ``fine`` with a candidate 3-D
quadrature (partner, angles, impact, azimuths; e.g. 6,16,6,12):
operator evaluations and CPU time (``time.process_time``, the median of ``--repeats`` solves after
a warm-up solve) and the ratio to standard measured in the same run.

Accuracy: each fine setting, and standard, against a reference with the same grids (the fine
preset's points (48, 96)) and a much finer quadrature (``REFERENCE``: partner 12, angles 32,
impact 16, azimuths 20; every size above fine's 6, 24, 10, 12, and the double of 6,16,8,10), on the
scenes above and on held-out 3-D scenes of the calibration suite (``--held-out``; design points of
``tests/benchmarks/error_calibration.py``, never used to choose the quadrature).  Sharing the
grids, the reference sees fine's quadrature error; fine's grid part (two-grid change of the
Richardson pair) does not depend on the quadrature.  Printed per scene and quantity (T_i,
T_1/T_2, a2_i, a3_i; the species with the largest true/reported): the true error |X - X_ref|,
the reported ``X_error`` and F_q times the quadrature part of the error budget; and the coverage
(fraction of values with true error <= reported error) per setting.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

QUANTITIES = ("temperature", "temperature_ratio", "a2", "a3")
#: the reference: fine's grids, a much finer quadrature, no quadrature check of its own
REFERENCE = {"partner": 12, "angles": 32, "impact": 16, "azimuths": 20,
             "quadrature_check": False}
#: issue 17's 3-D mixture (README speed table)
MIX3D = {"name": "mix3d", "system": {"dimension": 3},
         "collisions": {"restitution": [[0.9, 0.8], [0.8, 0.7]]},
         "bath": {"recipe": "2", "rate": 0.1, "temperature": 1.0},
         "species": [{"name": "a", "mass": 1.0, "diameter": 1.0, "density": 0.5},
                     {"name": "b", "mass": 4.0, "diameter": 2.0, "density": 0.5}]}
#: held-out 3-D design points of the calibration suite (two species, strong and weak baths)
HELD_OUT = ("a0.9_S2_m10_x0.1_s2_tb0.3_d3_r2", "a0.1_S2_m10_x0.9_s2_tb300_d3_rwhite_noise")


def scenes_3d() -> dict:
    """{name: scene} of the 3-D built-in scenes the grid solver treats, and ``mix3d``."""
    from kinetic.errors import SolverError
    from kinetic.methods.grid_pipeline import check_scene
    from kinetic.scene import Scene, builtin_scenes, load_scene

    out = {}
    for name in builtin_scenes():
        sc = load_scene(name)
        if sc.dimension != 3:
            continue
        try:
            check_scene(sc)
        except SolverError:
            continue
        out[name] = sc
    out["mix3d"] = Scene.from_dict(MIX3D, name="mix3d")
    return out


def held_out_scenes(names) -> dict:
    """{label: scene} of design points of the calibration suite."""
    from error_calibration import design_points, point_label, point_scene

    pts = {point_label(p): p for p in design_points()}
    missing = [n for n in names if n not in pts]
    if missing:
        raise SystemExit(f"--held-out: unknown design point(s) {missing}; "
                         "list them with error_calibration.py --list")
    return {n: point_scene(pts[n]) for n in names}


def settings(candidate) -> dict:
    """{label: (preset, options)} of the timed settings; ``candidate``: None or the string
    "partner,angles,impact,azimuths" of a candidate 3-D rule for fine."""
    out = {"standard": ("standard", {}), "fine": ("fine", {})}
    if candidate:
        try:
            sizes = [int(x) for x in candidate.split(",")]
        except ValueError:
            sizes = []
        if len(sizes) != 4 or min(sizes) < 1:
            raise SystemExit(f"--fine-3d = {candidate!r}: need four positive integers "
                             "partner,angles,impact,azimuths")
        keys = ("partner", "angles", "impact", "azimuths")
        out[f"fine ({candidate})"] = ("fine", dict(zip(keys, sizes)))
    return out


def solve(scene, preset, options):
    """(dataset, CPU seconds) of one grid solve."""
    from kinetic.methods.grid import solve as grid_solve

    t = time.process_time()
    ds = grid_solve(scene, preset=preset, **options)
    return ds, time.process_time() - t


def timed(scene, preset, options, repeats) -> dict:
    """Warm-up solve, then the median CPU time of ``repeats`` solves; the warm-up's dataset."""
    ds, _ = solve(scene, preset, options)
    cpu = [solve(scene, preset, options)[1] for _ in range(repeats)]
    return {"ds": ds, "evaluations": int(ds["iterations"]), "cpu": statistics.median(cpu),
            "cpu_all": cpu, "status": int(ds["status"])}


def cost_table(scenes, sets, repeats) -> dict:
    """{scene: {setting: timed(...)}}, printed as it goes."""
    out = {}
    for name, sc in scenes.items():
        out[name] = {}
        for label, (preset, opts) in sets.items():
            out[name][label] = r = timed(sc, preset, opts, repeats)
            print(f"  {name:<12} {label:<14} evaluations {r['evaluations']:3d}  CPU "
                  f"{r['cpu']:7.2f} s (runs {', '.join(f'{c:.2f}' for c in r['cpu_all'])})"
                  f"  status {r['status']}", flush=True)
    return out


def print_cost(table) -> None:
    labels = list(next(iter(table.values())))
    head = " | ".join(f"{lab}: evaluations, CPU s" for lab in labels)
    print(f"\n| scene | {head} | " + " | ".join(f"{lab} / standard" for lab in labels[1:]) + " |")
    print("|---|" + "---|" * (2 * len(labels) - 1))
    for name, row in table.items():
        std = row["standard"]["cpu"]
        cells = " | ".join(f"{row[lab]['evaluations']}, {row[lab]['cpu']:.2f}" for lab in labels)
        ratios = " | ".join(f"{row[lab]['cpu'] / std:.2f}x" for lab in labels[1:])
        print(f"| {name} | {cells} | {ratios} |")


def values(ds) -> dict:
    return {k: np.atleast_1d(ds[k].values).astype(float) for k in QUANTITIES if k in ds}


def compare(ds, ref) -> dict:
    """{quantity: (true, reported, F_q x quadrature part)} at the value of largest
    true/reported, and the element-wise coverage counts (covered, total)."""
    budget = json.loads(ds.attrs["error_budget"])
    got, want = values(ds), values(ref)
    out, cov, n = {}, 0, 0
    for k in got:
        true = np.abs(got[k] - want[k])
        rep = np.atleast_1d(ds[k + "_error"].values).astype(float)
        q = budget[k]["quadrature"]
        qpart = (np.atleast_1d(q).astype(float) * budget[k]["quadrature_safety"]
                 if not isinstance(q, str) else np.full_like(rep, np.nan))
        j = int(np.argmax(true / np.where(rep > 0, rep, np.inf)))
        out[k] = (float(true[j]), float(rep[j]), float(qpart[j]))
        cov += int(np.sum(true <= rep))
        n += true.size
    return {"quantities": out, "covered": cov, "n": n}


def accuracy(scenes, datasets) -> dict:
    """{scene: {"reference": wall, setting: compare(...)}}; ``datasets[scene][setting]`` given
    (from the cost runs) or solved here."""
    out = {}
    for name, sc in scenes.items():
        ref, cpu = solve(sc, "fine", dict(REFERENCE))
        out[name] = {"reference_cpu": cpu, "reference_status": int(ref["status"])}
        print(f"| {name} | reference: CPU {cpu:.1f} s, status {int(ref['status'])} | | | | | |",
              flush=True)
        for label, ds in datasets[name].items():
            out[name][label] = c = compare(ds, ref)
            for k, (true, rep, qp) in c["quantities"].items():
                print(f"| {name} | {label} | {k} | {true:.2e} | {rep:.2e} | {qp:.2e} | "
                      f"{true / rep:.3f} |", flush=True)
    return out


def print_accuracy(acc) -> None:
    """Coverage per setting over all scenes (the rows were printed as the scenes finished)."""
    totals = {}
    for row in acc.values():
        for label, c in row.items():
            if not isinstance(c, dict):
                continue
            t = totals.setdefault(label, [0, 0, 0.0])
            t[0] += c["covered"]
            t[1] += c["n"]
            for true, rep, _ in c["quantities"].values():
                t[2] = max(t[2], true / rep if rep > 0 else np.inf)
    print("\n| setting | values | covered | coverage | worst true / reported |\n|---|---|---|---|---|")
    for label, (cov, n, worst) in totals.items():
        print(f"| {label} | {n} | {cov} | {cov / n:.1%} | {worst:.3f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenes", default=None, help="comma-separated subset of the 3-D scenes")
    ap.add_argument("--held-out", default=",".join(HELD_OUT),
                    help="comma-separated design points for the accuracy check ('' for none)")
    ap.add_argument("--no-accuracy", action="store_true", help="the cost table only")
    ap.add_argument("--fine-3d", default=None,
                    help="also fine with this 3-D quadrature: partner,angles,impact,azimuths")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit(f"--repeats = {args.repeats}: need at least 1")
    from kinetic.grid.presets import PRESETS

    scenes = scenes_3d()
    if args.scenes:
        want = args.scenes.split(",")
        scenes = {k: v for k, v in scenes.items() if k in want}
    sets = settings(args.fine_3d)
    f3 = PRESETS["fine"].for_dimension(3).resolution
    print(f"threads {os.environ['NUMBA_NUM_THREADS']}; repeats {args.repeats}; fine's 3-D "
          f"quadrature {f3}; scenes {', '.join(scenes)}", flush=True)
    table = cost_table(scenes, sets, args.repeats)
    print_cost(table)
    report = {"cost": {n: {lab: {k: v for k, v in r.items() if k != "ds"}
                           for lab, r in row.items()} for n, row in table.items()}}
    if not args.no_accuracy:
        held = held_out_scenes([n for n in args.held_out.split(",") if n])
        data = {n: {lab: r["ds"] for lab, r in row.items()} for n, row in table.items()}
        for n, sc in held.items():
            data[n] = {lab: solve(sc, p, o)[0] for lab, (p, o) in sets.items()}
        print(f"\nreference: fine grids, quadrature {REFERENCE}\n\n| scene | setting | quantity | "
              "true error | reported error | F_q x quadrature part | true / reported |\n"
              "|---|---|---|---|---|---|---|", flush=True)
        acc = accuracy({**scenes, **held}, data)
        print_accuracy(acc)
        report["accuracy"] = acc
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
