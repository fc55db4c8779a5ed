"""Benchmark: relaxation of undriven two-temperature mixtures (bath recipe "none").

    python tests/benchmarks/relax_undriven.py [preset] [t_end] [repeats]

From T_i = (3, 0.2) at alpha = 0.8 with masses (1, 2) and (0.5, 5), and paper_default with
``[bath] recipe = "none"`` (alpha = 0.5, masses 0.5 and 5): steps, operator evaluations,
Jacobians, regrids and the median CPU time (time.process_time, BLAS single-threaded) of the
relaxation without error bars (``errors=False``), then T_1/T_2 at t_end against the HCS ratio of
kinetic.cooling.solve_hcs at the same preset and zeta / sqrt(T) of the cooling frame against
the HCS value.
"""
import json
import sys
import time

import numpy as np

from kinetic.cooling import solve_hcs
from kinetic.relaxation import relax
from kinetic.scene import Scene, load_scene


def scenes():
    def mixture(masses):
        return Scene.from_dict({
            "name": f"undriven_{masses[0]:g}_{masses[1]:g}", "system": {"dimension": 2},
            "collisions": {"restitution": 0.8}, "bath": {"recipe": "none", "temperature": 1.0},
            "species": [{"name": f"s{k}", "mass": m, "diameter": 1.0, "density": 0.5}
                        for k, m in enumerate(masses)]})

    d = load_scene("paper_default").to_dict()
    d["bath"] = {"recipe": "none", "temperature": 1.0}
    return [mixture((1.0, 2.0)), mixture((0.5, 5.0)), Scene.from_dict(d)]


def main(preset="quick", t_end=30.0, repeats=3):
    for s in scenes():
        cpu = []
        for _ in range(repeats):
            c0 = time.process_time()
            ds = relax(s, t_end, output_times=[0.0, t_end], preset=preset, initial=[3.0, 0.2],
                       errors=False)
            cpu.append(time.process_time() - c0)
        st = json.loads(ds.attrs["relax_stats"])
        h = solve_hcs(s, preset=preset)
        T = ds.temperature_t.values[-1]
        k = float(ds.frame_cooling_rate_t.values[-1]) / np.sqrt(T @ s.concentrations)
        k_hcs = float(h.cooling_rate.values[0]) / np.sqrt(float(h.temperature.values
                                                                @ s.concentrations))
        print(f"{s.name:28s} {preset}: {ds.attrs['message']}, {st['steps']} steps, "
              f"{st['evals']} evaluations, {st['jacs']} Jacobians, {st['regrids']} regrids, "
              f"{np.median(cpu):.2f} s CPU (median of {repeats}); T_1/T_2 = "
              f"{float(ds.temperature_ratio_t.values[-1]):.6f} (HCS "
              f"{float(h.temperature_ratio):.6f}), zeta/sqrt(T) = {k:.6f} (HCS {k_hcs:.6f})")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else "quick", float(args[1]) if len(args) > 1 else 30.0,
         int(args[2]) if len(args) > 2 else 3)
