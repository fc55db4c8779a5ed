"""Cartesian reference of the anisotropic bath: the accurate quadrature solved to a small residual
on two grids, fourth-order Richardson extrapolation, and the refined quadrature's change.

    NUMBA_NUM_THREADS=1 python tests/benchmarks/cartesian_bath_reference.py [N1 N2] [--c-max C]
        [--iso | --bath TX,TY]

Scene ``paper_default`` with the bath [1.5, 0.5] (``--bath``: [TX, TY]; ``--iso``:
paper_default itself). Grids placed as in the ``draft`` preset (its sizing solve, then its first
grid with the cheap quadrature, Newton-Krylov to 1e-6, as the start); on N1 and N2 (default 64
and 96) the accurate quadrature of ``draft`` (``PRESETS["draft"].defect``) is
solved by Anderson-accelerated Richardson (the draft's two-level preconditioner; Newton-Krylov
where it fails) to a max relative residual of 1e-8, each grid started from the previous one.
The extrapolated X = X_2 + (X_2 - X_1) / ((N2/N1)^4 - 1); the quadrature part: on N1 the
solution of R_a + (R_a' - R_a)(u_1) = 0 (a' = ``refined(a)``, the defect fixed at u_1;
Newton-Krylov where the Richardson step is rejected) minus X_1, added to the extrapolation.
Prints T_i, T per axis and a2 of every stage; the reference is the last line.

Measured (bath [1.5, 0.5], 64 and 96, c_max 6.5; about 4 CPU minutes): X_64 = 0.1371559,
0.2851640 (T_i), extrapolation's grid part <= 6e-6 relative in T, 3e-5 in a2; the refined
quadrature's change on 64^2 -3.1e-5, -6.3e-5 (T_i), -3.3e-5, -2.9e-5, -7.5e-5, -4.2e-5 (T per
axis), +6.4e-5, +7.3e-5 (a2, relative); reference T_i = 0.1371537, 0.2851381, T per axis
0.1615621, 0.1127452, 0.3608583, 0.2094180, a2 0.0482345, 0.0667367. Bath [1.4, 0.6]
(``--bath 1.4,0.6``): grid part <= 5e-6 in T, 4e-5 in a2, refined change -1.9e-5 to -4.0e-5 in
T; reference T_i = 0.1374034, 0.2858353, T per axis 0.1568923, 0.1179144, 0.3463025, 0.2253681,
a2 0.0390989, 0.0514566 (the same with the local bound on the extrapolation, to 7 digits). Bath
[1.3, 0.7] (with the local bound; 156 s CPU): grid part <= 5.2e-6 in T_i,k, 4.8e-5 in a2,
refined change -1.4e-5 to -3.0e-5 in T_i,k; reference T_i = 0.1375945, 0.2863684, T per axis
0.1521897, 0.1229993, 0.3316563, 0.2410805, a2 0.0320982, 0.0397645.
"""
import sys
import time

import numpy as np

from kinetic import anisotropic as an
from kinetic import anisotropic_build as ab
from kinetic.operators.cartesian_defect import quadrature_defect
from kinetic.scene import load_scene
from kinetic.solvers.anderson import anderson_richardson
from kinetic.solvers.cartesian_two_level import TwoLevelProblem
from kinetic.solvers.newton_krylov import Problem, newton_krylov


def _scal(sc, grids, r):
    sol = ab.Solution(grids, r.u, r, [g.moments(u, m) for g, u, m in zip(grids, r.u, sc.masses)])
    s = ab.scalars(sc, sol)
    return sol, np.concatenate([s["temperature"], s["temperature_axis"].ravel(), s["a2"]])


def main(points=(64, 96), c_max=6.5, bath=(1.5, 0.5)):
    sc = load_scene("paper_default")
    if bath is not None:
        sc = sc.with_fields({"bath.temperature": list(bath)})
    drv = an.driving(sc)
    p = an.PRESETS["draft"]
    acc = p.defect
    theta, drift = an.start_state(sc, drv)
    for cm in (p.sizing_c_max, p.c_max):      # as ``anisotropic.solve``: the full width where
        s = ab.solve_on(sc, drv, theta, drift, p.sizing_points, cm,  # the narrow one stalls
                        an.PRESETS["quick"].resolution, ab.maxwellian_start(sc, theta, drift),
                        p.sizing_tol)
        if s.result.converged:
            break
    theta = np.array([m["temperature_axis"] for m in s.moments])
    drift = np.array([m["drift"] for m in s.moments])
    # a first level as in the pipeline (its first grid, the cheap quadrature): the tails
    # extrapolated from the sizing grid (c_max 5) make the two-level preconditioner singular
    s = ab.solve_on(sc, drv, theta, drift, p.points[0], c_max, p.resolution,
                    ab.transfer_start(s), 1e-6, coarse_points=p.coarse_points)
    start = ab.transfer_start(s)
    coarse = ab.build(sc, drv, theta, drift, p.coarse_points, c_max, p.resolution)
    out = []
    print("columns: T_1 T_2 | T_1x T_1y T_2x T_2y | a2_1 a2_2")
    for N in points:
        t0 = time.process_time()
        grids, op, fps = ab.build(sc, drv, theta, drift, N, c_max, acc)
        pb = TwoLevelProblem(sc, grids, op, fps, coarse=coarse)
        r = anderson_richardson(pb, start(grids), tol=1e-8, max_iter=40, depth=5)
        if not r.converged:
            r2 = newton_krylov(TwoLevelProblem(sc, grids, op, fps, coarse=coarse),
                               start(grids), tol=1e-8, max_newton=40)
            r2.operator_calls += r.operator_calls
            r = r2
        sol, x = _scal(sc, grids, r)
        out.append((N, sol, x, pb))
        start = ab.transfer_start(sol)
        print(f"N = {N}: {r.message}, {r.operator_calls} calls, {time.process_time() - t0:.0f}"
              f" s CPU\n  {np.array2string(x, precision=7)}")
    (n1, s1, x1, p1), (n2, s2, x2, p2) = out[0], out[-1]
    ext = x2 + (x2 - x1) / ((n2 / n1) ** 4 - 1.0)
    print(f"extrapolated (grid part |X_2 - X_1| / {((n2 / n1) ** 4 - 1):.2f}):\n"
          f"  {np.array2string(ext, precision=7)}\n  relative grid part "
          f"{np.array2string(np.abs(x2 - x1) / ((n2 / n1) ** 4 - 1) / np.abs(ext), precision=2)}")
    t0 = time.process_time()
    grids = s1.grids
    pr = Problem(sc, *ab.build(sc, drv, theta, drift, n1, c_max, ab.refined(acc)))
    d = quadrature_defect(pr, Problem(sc, *ab.build(sc, drv, theta, drift, n1, c_max, acc)),
                          s1.u)
    p1.source = np.concatenate([x.ravel() for x in d])
    r = anderson_richardson(p1, s1.u, tol=1e-7, max_iter=20, depth=5)
    if not r.converged:
        # the refined defect is noise in the far tails, where the Richardson step's max
        # residual grows: Newton-Krylov from there
        r = newton_krylov(p1, r.u, tol=1e-7, max_newton=20)
    _, xq = _scal(sc, grids, r)
    print(f"refined-quadrature change on {n1}^2 ({r.message}, "
          f"{time.process_time() - t0:.0f} s CPU):\n  relative "
          f"{np.array2string((xq - x1) / np.abs(x1), precision=2)}")
    ref = ext + (xq - x1)
    print(f"reference:\n  {np.array2string(ref, precision=7)}")


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
    argv = list(sys.argv[1:])

    def option(name, default):
        if name not in argv:
            return default
        i = argv.index(name)
        value = argv[i + 1]
        del argv[i:i + 2]
        return value
    cm = float(option("--c-max", 6.5))
    bath = tuple(float(x) for x in option("--bath", "1.5,0.5").split(","))
    args = [a for a in argv if not a.startswith("--")]
    main(tuple(int(a) for a in args[:2]) if len(args) >= 2 else (64, 96), cm,
         None if "--iso" in argv else bath)
