"""Cost of one collision-operator evaluation (with Jacobian) against grid and quadrature size.

Times ``CollisionOperator.evaluate(u, jac=True)`` on Maxwellians for the default scene: a ladder
of grid points N at the standard quadrature and a ladder of quadrature sizes Q = partner x angles
x impact at N = 48; medians of repeated calls after a warm-up, one numba thread unless
NUMBA_NUM_THREADS says otherwise. Prints the fitted exponents of time ~ N^p and ~ Q^q (the
kernel is linear in both: every node has its own Q samples per partner panel).

    NUMBA_NUM_THREADS=1 python tests/benchmarks/operator_cost.py
"""
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from kinetic.closure import closure_temperatures  # noqa: E402
from kinetic.operators.collision import CollisionOperator, Resolution  # noqa: E402
from kinetic.scene import load_scene  # noqa: E402
from kinetic.methods.grid_pipeline import build as _build  # noqa: E402


def timing(scene, N, res, repeats=5):
    T = closure_temperatures(scene).temperature
    grids, op, _ = _build(scene, T, np.full(scene.n_species, 10.0), N, res)
    u = [g.maxwellian_log(n, m, t) for g, n, m, t in zip(grids, scene.densities, scene.masses, T)]
    op.evaluate(u, jac=True)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        op.evaluate(u, jac=True)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def fit(x, y):
    return np.polyfit(np.log(x), np.log(y), 1)[0]


def main():
    scene = load_scene("paper_default")
    base = Resolution(4, 7.0, 12, 6, 8)
    Ns = [24, 48, 96, 192]
    tN = [timing(scene, N, base) for N in Ns]
    for N, t in zip(Ns, tN):
        print(f"N = {N:4d}: {t * 1e3:8.2f} ms per evaluation (quadrature 4 x 12 x 6)")
    quads = [(4, 12, 6), (6, 16, 8), (8, 24, 10), (8, 32, 14)]
    Q = [p * a * i for p, a, i in quads]
    tQ = [timing(scene, 48, Resolution(p, 7.0, a, i, 8)) for p, a, i in quads]
    for (p, a, i), q, t in zip(quads, Q, tQ):
        print(f"Q = {p} x {a} x {i} = {q:5d}: {t * 1e3:8.2f} ms per evaluation (N = 48)")
    print(f"time per evaluation ~ N^{fit(Ns, tN):.2f} (N = {Ns[0]}..{Ns[-1]}), "
          f"~ Q^{fit(Q, tQ):.2f} (Q = {Q[0]}..{Q[-1]}); threads = {os.environ['NUMBA_NUM_THREADS']}")


if __name__ == "__main__":
    main()
