"""Convergence table of the grid solver (issue: accuracy of the presets).

For a scene, solves on a ladder of single grids (fixed quadrature) and a ladder of quadrature
sizes (fixed grid), then each preset, and compares everything with a reference (two fine grids,
Richardson-extrapolated, quadrature beyond the fine preset). Prints Markdown tables of
T_1/T_2, a2_i and the deviations from the reference, with wall times.

    python tests/benchmarks/grid_convergence.py                      # paper_default
    python tests/benchmarks/grid_convergence.py inelastic_alpha02_mass10 --quick
"""
import argparse
import time

import numpy as np

from kinetic.scene import load_scene
from kinetic.grid.presets import PRESETS
from kinetic.methods.grid import solve


def run(scene, preset, **over):
    t = time.perf_counter()
    ds = solve(scene, preset=preset, **over)
    wall = time.perf_counter() - t
    ratio = float(ds.temperature_ratio) if "temperature_ratio" in ds else np.nan
    return {"ratio": ratio, "a2": ds.a2.values.copy(), "T": ds.temperature.values.copy(),
            "err_ratio": float(ds.temperature_ratio_error) if "temperature_ratio_error" in ds
            else np.nan, "a2_err": ds.a2_error.values.copy(), "calls": int(ds.iterations),
            "wall": wall, "eres": float(np.abs(ds.energy_residual.values).max()),
            "status": int(ds.status)}


def row(label, r, ref):
    d_ratio = abs(r["ratio"] / ref["ratio"] - 1.0)
    d_a2 = np.abs(r["a2"] - ref["a2"]).max()
    a2 = " ".join(f"{x:.6f}" for x in r["a2"])
    return (f"| {label} | {r['ratio']:.7f} | {d_ratio:.1e} | {a2} | {d_a2:.1e} | "
            f"{r['err_ratio']:.1e} | {r['eres']:.1e} | {r['calls']} | {r['wall']:.2f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default="paper_default")
    ap.add_argument("--quick", action="store_true", help="shorter ladders")
    args = ap.parse_args()
    scene = load_scene(args.scene)
    solve(scene, preset="draft")  # compile / warm caches
    ref = run(scene, "fine", points=(96, 192), partner=8, angles=32, impact=14, azimuths=16)
    head = ("| setting | T_1/T_2 | rel. dev. | a2_i | max abs dev. a2 | reported error (ratio) | "
            "energy residual | operator calls | wall s |\n|---|---|---|---|---|---|---|---|---|")
    print(f"# grid solver convergence, scene {args.scene}\n")
    print(f"reference: points (96, 192) Richardson, quadrature partner 8, angles 32, impact 14: "
          f"T_1/T_2 = {ref['ratio']:.8f}, a2 = {ref['a2']}\n")
    print("## single grids (standard quadrature)\n")
    print(head)
    ladder = (16, 24, 32, 48, 64, 96) if not args.quick else (16, 24, 48)
    for N in ladder:
        print(row(f"N = {N}", run(scene, "standard", points=(N,)), ref), flush=True)
    print("\n## quadrature (single grid N = 48)\n")
    print(head)
    q = [(4, 12, 6), (6, 16, 8), (6, 24, 10), (8, 32, 14)] if not args.quick else [(4, 12, 6),
                                                                                   (8, 32, 14)]
    for p, a, i in q:
        print(row(f"partner {p}, angles {a}, impact {i}",
                  run(scene, "standard", points=(48,), partner=p, angles=a, impact=i), ref),
              flush=True)
    print("\n## presets\n")
    print(head)
    for name in PRESETS:
        print(row(name, run(scene, name), ref), flush=True)


if __name__ == "__main__":
    main()
