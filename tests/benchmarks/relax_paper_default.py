"""Benchmark: relaxation of paper_default from T_i = (3, 0.2) to within 1e-6 of its steady state.

    python tests/benchmarks/relax_paper_default.py [preset] [t_end]

Prints the steady solve's wall time and operator evaluations (kinetic.methods.grid.solve), the
relaxation's (kinetic.relaxation.relax, scipy BDF with the exact Jacobian), the time t* after
which max_i |T_i(t)/T_i^ss - 1| < 1e-6, where T^ss is the steady state of the *same* discrete
system (SteadySolver from the relaxation's final state on its final grid), the wall time
spent up to t*, and the ratio to the steady solve (goal: <= 10), all without the error bars
(``errors=False``); then the cost of the error bars' companion relaxation (kinetic.relax_error)
to t_end. Times are CPU times of this process (time.process_time; the BLAS runs
single-threaded), robust on a shared machine.
"""
import json
import sys
import time

import numpy as np

from kinetic.diagnostics import moments
from kinetic.grid.radial import RadialGrid
from kinetic.operators.collision import CollisionOperator
from kinetic.operators.fokker_planck import FokkerPlanck
from kinetic.relax_error import companion_preset
from kinetic.relaxation import PRESETS, relax
from kinetic.scene import load_scene
from kinetic.methods.grid import solve
from kinetic.solvers.steady import SteadySolver


def main(preset="standard", t_end=120.0):
    s = load_scene("paper_default")
    solve(s, preset=preset)                        # compile and warm up
    t0 = time.process_time()
    st = solve(s, preset=preset)
    t_steady = time.process_time() - t0
    print(f"steady solve ({preset}): {t_steady:.2f} s CPU, {int(st.iterations)} operator "
          f"evaluations, T = {st.temperature.values}")
    marks = []
    t0 = time.process_time()
    times = np.unique(np.concatenate([np.linspace(0, 10, 41), np.linspace(10, t_end, 221)]))
    ds = relax(s, t_end, output_times=times, preset=preset, initial=[3.0, 0.2],
               progress=lambda t, te, T: marks.append((t, time.process_time() - t0)),
               errors=False)
    t_relax = time.process_time() - t0
    stats = json.loads(ds.attrs["relax_stats"])
    # the steady state of the same discrete system
    p = PRESETS[preset]
    grids = [RadialGrid(2, int(n), v, c) for n, v, c in json.loads(ds.attrs["final_grids"])]
    u = [np.log(f * n / (np.sqrt(2 * T / m)) ** 2) for f, n, T, m in
         zip(ds.f.values, s.densities, ds.temperature.values, s.masses)]
    op = CollisionOperator(s, grids, p.resolution)
    fp = [FokkerPlanck(g, s.friction[i], s.diffusion[i]) for i, g in enumerate(grids)]
    r = SteadySolver(op, fp, grids, s.densities).solve(u, tol=1e-12, picard_steps=0)
    T_ss = np.array([moments(g, ui, m).temperature for g, ui, m in zip(grids, r.u, s.masses)])
    dev = np.abs(ds.temperature_t.values / T_ss - 1).max(axis=1)
    bad = np.nonzero(dev >= 1e-6)[0]
    k = bad[-1] + 1 if bad.size else 0
    t_star = float(ds.t.values[k]) if k < ds.t.size else float("nan")
    mt = np.array(marks)
    wall_star = float(np.interp(t_star, mt[:, 0], mt[:, 1])) if np.isfinite(t_star) else np.nan
    print(f"relaxation ({preset}): {t_relax:.2f} s CPU to t = {t_end:g}; {stats['steps']} steps, "
          f"{stats['evals']} operator evaluations, {stats['jacs']} Jacobians, "
          f"{stats['regrids']} regrids, {stats['diag_evals']} output evaluations")
    print(f"linear tail (kinetic.relax_tail): {stats.get('tail')}")
    print(f"steady state of the same grids: T = {T_ss}, relative change of the relaxation's "
          f"final T: {np.abs(ds.temperature.values / T_ss - 1).max():.1e}")
    print(f"within 1e-6 of it from t* = {t_star:.4g} on; wall time to t*: {wall_star:.2f} s "
          f"= {wall_star / t_steady:.1f} steady solves (goal <= 10)")
    cp = companion_preset(p, preset)
    t0 = time.process_time()
    relax(s, t_end, output_times=times, preset=cp, initial=[3.0, 0.2], errors=False)
    t_comp = time.process_time() - t0
    print(f"error bars (kinetic.relax_error): the companion on {cp.points} points to t = "
          f"{t_end:g}: {t_comp:.2f} s CPU = {t_comp / t_steady:.1f} steady solves "
          f"({t_comp / t_relax:.2f} of the relaxation)")
    print(f"relaxation's end vs the steady solver: {ds.temperature.values - st.temperature.values}"
          f" (its error {st.temperature_error.values})")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "standard",
         float(sys.argv[2]) if len(sys.argv) > 2 else 120.0)
