"""Cost of one Cartesian collision-operator call against the grid size and the quadrature size.

    NUMBA_NUM_THREADS=1 python tests/benchmarks/cartesian_operator_cost.py [--quick]

Binary mixture ``paper_default`` (4 ordered pairs), Maxwellians at the closure temperatures.
Prints per setting: nodes per species, gain samples per node and pair, CPU time per call
(median of repeats; CPU time, not wall time, because the machine may be shared), and the cost
per sample. Then one steady solve at 64 x 64 per species started from a converged 24 x 24
solution (the pipeline's last stage), with its operator calls and CPU time.
"""
import sys
import time

import numpy as np

from kinetic import anisotropic as an
from kinetic.closure import closure_temperatures
from kinetic.operators.cartesian_collision import CartesianCollisionOperator, CartesianResolution
from kinetic.scene import load_scene


def per_call(sc, N, res, repeats=3):
    drv = an.driving(sc)
    th = closure_temperatures(sc).temperature
    theta = np.array([[t, t] for t in th])
    grids, _, _ = an.build(sc, drv, theta, np.zeros((2, 2)), N, 6.5, res)
    op = CartesianCollisionOperator(sc, grids, res)
    u = [g.maxwellian_log(n, m, t) for g, n, m, t in zip(grids, sc.densities, sc.masses, th)]
    op.evaluate(u)
    ts = []
    for _ in range(repeats):
        t0 = time.process_time()
        op.evaluate(u)
        ts.append(time.process_time() - t0)
    return float(np.median(ts))


def main(quick=False):
    sc = load_scene("paper_default")
    res = an.PRESETS["standard"].resolution
    print(f"quadrature {res}: {res.samples()} samples per node and pair")
    print(f"| N per axis | nodes/species | CPU ms per call | ns per sample |")
    print("|---|---|---|---|")
    sizes = (16, 24, 32) if quick else (16, 24, 32, 48, 64)
    rows = []
    for N in sizes:
        t = per_call(sc, N, res)
        rows.append((N * N, t))
        print(f"| {N} | {N * N} | {1e3 * t:.1f} | {1e9 * t / (4 * N * N * res.samples()):.1f} |")
    x, y = np.log([r[0] for r in rows]), np.log([r[1] for r in rows])
    print(f"cost ~ nodes^{np.polyfit(x, y, 1)[0]:.2f}")
    print()
    print("| quadrature (partner, width, range, angles, impact) | samples | CPU ms per call (N = 24) |")
    print("|---|---|---|")
    qs = []
    for r in (CartesianResolution(3, 1.5, 5.0, 10, 3), CartesianResolution(4, 1.5, 5.0, 12, 3),
              CartesianResolution(4, 1.0, 5.0, 16, 3), CartesianResolution(6, 1.0, 5.0, 24, 4)):
        t = per_call(sc, 24, r)
        qs.append((r.samples(), t))
        print(f"| {r.partner}, {r.panel_width}, {r.partner_range}, {r.angles}, {r.impact} | "
              f"{r.samples()} | {1e3 * t:.1f} |")
    x, y = np.log([q[0] for q in qs]), np.log([q[1] for q in qs])
    print(f"cost ~ samples^{np.polyfit(x, y, 1)[0]:.2f}")
    if quick:
        return
    print()
    # the last pipeline stage: 64^2 per species from a converged 24^2 solution
    drv = an.driving(sc)
    theta, drift = an.start_state(sc, drv)
    t0 = time.process_time()
    s0 = an.solve_on(sc, drv, theta, drift, 24, 6.5, res, an.maxwellian_start(sc, theta, drift),
                     1e-7)
    t1 = time.process_time()
    s1 = an.solve_on(sc, drv, theta, drift, 64, 6.5, res, an.transfer_start(s0), 1e-8)
    t2 = time.process_time()
    T = [m["temperature"] for m in s1.moments]
    print(f"24^2 solve: {s0.result.operator_calls} calls, {t1 - t0:.1f} s CPU; 64^2 from it: "
          f"{s1.result.operator_calls} calls ({s1.result.newton_steps} Newton, "
          f"{s1.result.linear_iterations} GMRES), {t2 - t1:.1f} s CPU; T = {np.round(T, 7)}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
