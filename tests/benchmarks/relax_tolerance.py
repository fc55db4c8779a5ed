"""Benchmark: what the relaxation's integrator tolerance buys, against a finer relaxation.

    python tests/benchmarks/relax_tolerance.py [preset] [atol,atol,...] [--reference=PRESET]

paper_default from T_i = (3, 0.2) to t = 30 (output every 0.25 to t = 10, then every 1): for
each absolute tolerance on ln f (RelaxPreset.atol) the CPU time, steps, operator evaluations,
and the largest relative deviation of T_i(t) from a reference relaxation (default: the
``fine`` preset with atol 1e-9 and regrid factor 1.5, about 7 CPU minutes), over t < 1,
1 <= t < 5, t >= 5 and at t = 30.  It also prints the jumps of T_i that the regrids of the
preset's relaxation make (the same f interpolated onto the new grid and integrated there).
The deviations that do not shrink with the tolerance are the grids' and the quadrature's
(the preset's accuracy); a tolerance far below them only costs steps.  CPU times of this
process (time.process_time; the BLAS single-threaded by the relaxation).
"""
import json
import sys
import time
from dataclasses import replace

import numpy as np

import kinetic.relax_loop as loop
from kinetic.diagnostics import moments
from kinetic.relaxation import PRESETS, relax
from kinetic.scene import load_scene

TIMES = np.unique(np.concatenate([np.linspace(0, 10, 41), np.linspace(10, 30, 21)]))


def run(scene, preset, jumps=None):
    t0 = time.process_time()
    ds = relax(scene, 30.0, output_times=TIMES, preset=preset, initial=[3.0, 0.2],
               errors=False)
    st = json.loads(ds.attrs["relax_stats"])
    return ds.temperature_t.values, time.process_time() - t0, st


def regrid_jumps(scene, preset):
    """Relative jump of T_i at every regrid of one relaxation (kinetic.relax_state._regrid)."""
    orig, out = loop._regrid, []

    def temps(rate, y):
        return np.array([moments(g, u, m).temperature
                         for g, u, m in zip(rate.grids, rate.normalised(y), scene.masses)])

    def watched(sc, rate, y, p):
        grids, theta, c_max, y2 = orig(sc, rate, y, p)
        after = loop.KineticRate(sc, grids, p.resolution, rate.comoving)
        out.append(temps(after, y2) / temps(rate, y) - 1.0)
        return grids, theta, c_max, y2

    loop._regrid = watched
    try:
        relax(scene, 10.0, preset=preset, initial=[3.0, 0.2], errors=False)
    finally:
        loop._regrid = orig
    return np.array(out)


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    opts = dict(a[2:].split("=", 1) for a in argv if a.startswith("--") and "=" in a)
    name = args[0] if args else "standard"
    atols = [float(x) for x in (args[1] if len(args) > 1 else "1e-7,1e-6,1e-5,1e-4").split(",")]
    s = load_scene("paper_default")
    relax(s, 0.5, preset="quick", initial=[3.0, 0.2], errors=False)      # compile
    ref_name = opts.get("reference", "fine")
    ref_p = replace(PRESETS[ref_name], atol=1e-9, regrid_factor=1.5)
    T_ref, cpu, st = run(s, ref_p)
    print(f"reference {ref_name} (atol 1e-9, regrid factor 1.5): {cpu:.1f} s CPU, "
          f"{st['steps']} steps, {st['evals']} evaluations")
    t = TIMES
    print(f"\n{name}: atol | CPU s | steps | evals | regrids | max |T_i/T_ref - 1|: t < 1 | "
          "1 <= t < 5 | t >= 5 | t = 30")
    for a in atols:
        T, cpu, st = run(s, replace(PRESETS[name], atol=a))
        e = np.abs(T / T_ref - 1.0)
        print(f"  {a:7.0e} | {cpu:6.2f} | {st['steps']:4d} | {st['evals']:4d} | "
              f"{st['regrids']:2d} | {e[t < 1].max():.2e} | {e[(t >= 1) & (t < 5)].max():.2e} | "
              f"{e[t >= 5].max():.2e} | {e[-1].max():.2e}")
    J = regrid_jumps(s, PRESETS[name])
    print(f"\nregrid jumps of T_i ({name}, default atol): largest |dT/T| = {np.abs(J).max():.1e}")
    for j in J:
        print("  " + "  ".join(f"{x:+.2e}" for x in j))


if __name__ == "__main__":
    main(sys.argv[1:])
