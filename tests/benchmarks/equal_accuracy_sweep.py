"""Benchmark (a script, not a test): grid against DSMC at equal accuracy, per sweep point.

    NUMBA_CACHE_DIR=<folder> NUMBA_NUM_THREADS=1 python tests/benchmarks/equal_accuracy_sweep.py \
        [--presets quick draft] [--step 0.05] [--repeats 3] [--dsmc-seeds 4]

Issue 17's goal: the grid at least 100x faster than the DSMC to reach a2 within 1e-3 on
``paper_default`` (in a warm process; a sweep's per-point cost counts), and the ratio at 1e-4.

Grid: a line of restitution values alpha = 0.5 - 2 step, ..., 0.5 (``paper_default`` has
alpha = 0.5; a Fig. 2 sweep has step 0.05), solved in one warm process as a sweep does it: the
first point cold, every next one continued from its neighbour's solution
(:mod:`kinetic.sweep.continuation`, the sweep's own start).  Printed per preset: the CPU time of a
cold solve and of a continued point (medians over ``repeats`` lines), and the a2 and T_1/T_2
errors of the point alpha = 0.5 against the fine preset.

DSMC: ``dsmc-seeds`` runs of the default particle number (1e4 and 4e4 particles, 300 mean free
times) give the a2 standard error's coefficient c in se = c / sqrt(CPU s) (worst species); the
time to reach a2 within eps is (c / eps)^2, its own bias aside.  The ratio printed is that time
over the grid's per-point CPU time (continued and cold) of the cheapest preset that reaches eps,
judged by its true error (against fine) and by its reported error (what a user can know).
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def grid_line(scene, preset, alphas, solve, start_from, state_of):
    """CPU seconds per point along ``alphas`` (first cold, then continued) and the last
    point's dataset."""
    cpu, prev, prev_scene = [], None, None
    for a in alphas:
        sc = scene.with_field("collisions.restitution", float(a))
        start = None
        if prev is not None:
            start = start_from(sc, [state_of(prev, prev_scene)])
        c0 = time.process_time()
        ds = solve(sc, method="grid", preset=preset, start=start)
        cpu.append(time.process_time() - c0)
        prev, prev_scene = ds, sc
    return cpu, prev


def dsmc_coefficient(scene, particles, t_mft, seeds):
    """Median over seeds of se(a2) * sqrt(CPU s), worst species."""
    from dsmc_check import homogeneous as H

    t = t_mft * scene.mean_free_time()
    H.run(scene, particles=500, time=2 * scene.mean_free_time(), progress=False)   # warm
    coef = []
    for s in range(seeds):
        c0 = time.process_time()
        ds = H.run(scene, particles=particles, time=t, seed=s, progress=False)
        cpu = time.process_time() - c0
        coef.append(float(np.max(ds["a2_stderr"].values)) * np.sqrt(cpu))
    return float(np.median(coef))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--presets", nargs="+", default=["quick", "draft", "standard"])
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dsmc-seeds", type=int, default=4)
    a = ap.parse_args()
    import kinetic
    from kinetic.scene import load_scene
    from kinetic.sweep.continuation import start_from, state_of

    scene = load_scene("paper_default")
    alphas = 0.5 + a.step * np.arange(-2, 1)
    ref = kinetic.solve(scene, method="grid", preset="fine")
    a2_ref, r_ref = ref["a2"].values, float(ref["temperature_ratio"].values)
    rows = []
    for p in a.presets:
        grid_line(scene, p, alphas, kinetic.solve, start_from, state_of)   # warm this preset
        cold, cont = [], []
        for _ in range(a.repeats):
            cpu, ds = grid_line(scene, p, alphas, kinetic.solve, start_from, state_of)
            cold.append(cpu[0])
            cont.extend(cpu[1:])
        err_a2 = float(np.max(np.abs(ds["a2"].values - a2_ref)))
        err_r = abs(float(ds["temperature_ratio"].values) - r_ref)
        rows.append((p, float(np.median(cold)), float(np.median(cont)), err_a2, err_r,
                     float(np.max(ds["a2_error"].values))))
    coefs = {n: dsmc_coefficient(scene, n, 300.0, a.dsmc_seeds) for n in (10_000, 40_000)}
    c = min(coefs.values())
    print(f"paper_default, alpha line {', '.join(f'{x:.2f}' for x in alphas)}; reference fine: "
          f"a2 = {', '.join(f'{x:.6f}' for x in a2_ref)}, T1/T2 = {r_ref:.7f}")
    print("DSMC: se(a2) * sqrt(CPU s) = " + ", ".join(f"{v:.3g} ({n} particles)"
                                                       for n, v in coefs.items()))
    print("| preset | CPU cold s | CPU continued point s | err a2 | reported a2 error | err T1/T2 |")
    print("|---|---|---|---|---|---|")
    for p, tc, tn, ea, er, rep in rows:
        print(f"| {p} | {tc:.3f} | {tn:.3f} | {ea:.2e} | {rep:.2e} | {er:.2e} |")
    for eps in (1e-3, 1e-4):
        td = (c / eps) ** 2
        for what, k in (("true error", 3), ("reported error", 5)):
            ok = [r for r in rows if r[k] <= eps]
            if not ok:
                print(f"a2 within {eps:g} by the {what}: no preset of {a.presets}")
                continue
            best = min(ok, key=lambda r: r[2])
            print(f"a2 within {eps:g} by the {what}: cheapest preset {best[0]}, continued point "
                  f"{best[2]:.3f} s (cold {best[1]:.3f} s); DSMC {td:.3g} s; ratio "
                  f"{td / best[2]:.0f} (cold {td / best[1]:.0f})")

if __name__ == "__main__":
    main()
