"""Cost of one Cartesian collision-operator call against the grid size and the quadrature size.

    NUMBA_NUM_THREADS=1 python tests/benchmarks/cartesian_operator_cost.py [--quick | --solve-only]
        [--draft-pipeline]
    NUMBA_NUM_THREADS=1 python tests/benchmarks/cartesian_operator_cost.py --preset [NAME]
        [--bath [TX,TY]]

Binary mixture ``paper_default`` (4 ordered pairs), Maxwellians at the closure temperatures.
Prints per setting: nodes per species, gain samples per node and pair, CPU time per call
(median of repeats; CPU time, not wall time, because the machine may be shared), and the cost
per sample. Then the binary mixture solved at 64 x 64 per species (``solve_64``): operator
calls, Newton and GMRES iterations and CPU time per stage, the total, and T_i and a2 against
the radial solver's fine preset (``--solve-only``: that part alone; the quick quadrature
with the 32 x 32 quadrature defect, or with ``--draft-pipeline`` the draft quadrature at both
levels). ``--preset``: ``anisotropic.solve`` with the preset NAME (``draft``, the default of
``kinetic run``), on paper_default or with ``--bath`` on its bath [1.5, 0.5] (``--bath TX,TY``:
the bath [TX, TY]): CPU time of the whole solve (dataset included), the stage table, the status,
T_i per axis and a2 with their error bars, and their errors where a reference is stored
(``BATH_REFERENCE``).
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
    solve_64(sc)


def solve_64(sc, pipeline="defect"):
    """Binary mixture at 64 x 64 per species. ``pipeline = "defect"``: sizing solve (16 x 16,
    c_max 5, quick quadrature, tol 1e-2) -> 32 x 32 with the quick quadrature (tol 1e-4) ->
    its quadrature defect against the accurate quadrature (4, 1.0, 5, 16, 5) on 32 x 32 (one
    call each) -> 32 x 32 with quick + defect -> 64 x 64 with the quick quadrature plus the
    carried defect by preconditioned Richardson to 3e-5 (``operators.cartesian_defect``).
    ``"draft"``: sizing (tol 1e-3) -> 32 x 32 -> 64 x 64 with the draft quadrature (Newton-
    Krylov to 1e-5, the pipeline before). Two-level preconditioner (coarse grid 12 x 12, the
    draft pipeline's 16 x 16). T_i and a2 against the radial solver's fine preset. For the
    Richardson stage the "Newton" column counts its iterations. CPU times on a shared
    2-core machine vary by up to 2x between runs: compare the calls."""
    from kinetic.methods.grid import solve as radial_solve
    from kinetic.operators.cartesian_defect import defect_corrected

    drv = an.driving(sc)
    rows = []
    t0 = time.process_time()
    theta, drift = an.start_state(sc, drv)
    # the sizing solve only places the grids: tol 1e-2 (the draft pipeline's 1e-3: 24 calls)
    s = an.solve_on(sc, drv, theta, drift, 16, 5.0, an.PRESETS["quick"].resolution,
                    an.maxwellian_start(sc, theta, drift), 1e-2 if pipeline == "defect" else 1e-3)
    rows.append(("sizing 16^2", s, time.process_time() - t0))
    theta = np.array([m["temperature_axis"] for m in s.moments])
    drift = np.array([m["drift"] for m in s.moments])
    if pipeline == "defect":
        more, _, s = defect_corrected(sc, drv, theta, drift, an.transfer_start(s),
                                      an.PRESETS["quick"].resolution, ACCURATE)
        rows += more
    else:
        for N in (32, 64):
            t1 = time.process_time()
            s = an.solve_on(sc, drv, theta, drift, N, 6.5, an.PRESETS["draft"].resolution,
                            an.transfer_start(s), 1e-5, coarse_points=16)
            rows.append((f"{N}^2", s, time.process_time() - t1))
    total = time.process_time() - t0
    print(f"pipeline {pipeline}")
    print("| stage | operator calls | Newton | GMRES | CPU s | max residual |")
    print("|---|---|---|---|---|---|")
    for name, st, t in rows:
        if st is None:
            print(f"| {name} | 2 (one per quadrature) | | | {t:.2f} | |")
            continue
        r = st.result
        print(f"| {name} | {r.operator_calls} | {r.newton_steps} | {r.linear_iterations} | "
              f"{t:.2f} | {r.residual:.1e} |")
    print(f"total CPU time of the 64^2 binary-mixture solve: {total:.1f} s")
    ref = radial_solve(sc, "fine")
    T = np.array([m["temperature"] for m in s.moments])
    a2 = np.array([m["a2"] for m in s.moments])
    Tr, a2r = ref.temperature.values, ref.a2.values
    fmt = {"float": "{:.1e}".format}
    print(f"T_i = {np.round(T, 7)} vs radial fine {np.round(Tr, 7)}: relative error "
          f"{np.array2string((T - Tr) / Tr, formatter=fmt)}")
    print(f"a2 = {np.round(a2, 6)} vs radial fine {np.round(a2r, 6)}: error "
          f"{np.array2string(a2 - a2r, formatter=fmt)}")


ACCURATE = CartesianResolution(4, 1.0, 5.0, 16, 5)
"""Quadrature of the defect: within 1e-5 in T_i of (8, 1.0, 6, 32, 7) at 32 x 32 on
paper_default (partner points per thermal speed and impact points dominate)."""


BATH_REFERENCES = {
    (1.5, 0.5): {"temperature": (0.1371537, 0.2851381),
                 "temperature_axis": (0.1615621, 0.1127452, 0.3608583, 0.2094180),
                 "a2": (0.0482345, 0.0667367)},
    (1.4, 0.6): {"temperature": (0.1374034, 0.2858353),
                 "temperature_axis": (0.1568923, 0.1179144, 0.3463025, 0.2253681),
                 "a2": (0.0390989, 0.0514566)},
    (1.3, 0.7): {"temperature": (0.1375945, 0.2863684),
                 "temperature_axis": (0.1521897, 0.1229993, 0.3316563, 0.2410805),
                 "a2": (0.0320982, 0.0397645)},
    (1.2, 0.8): {"temperature": (0.1377295, 0.2867451),
                 "temperature_axis": (0.1474496, 0.1280095, 0.3169077, 0.2565825),
                 "a2": (0.0271513, 0.0315117)},
}
"""Cartesian references of the baths (``cartesian_bath_reference.py``: the accurate quadrature
on 64^2 and 96^2 extrapolated, plus the refined quadrature's change on 64^2). [1.5, 0.5]: grid
part <= 6e-6 relative in T; the earlier one (96^2 plus the refined change) within 1e-5.
[1.4, 0.6] the same with and without the local bound on the extrapolation (to 7 digits);
[1.3, 0.7]: grid part <= 5.2e-6 in T_i,k, refined change -1.4e-5 to -3.0e-5; [1.2, 0.8]: grid
part <= 5.3e-6, refined change -1.1e-5 to -2.9e-5 (both with the local bound, 156-167 s CPU)."""
BATH_REFERENCE = BATH_REFERENCES[(1.5, 0.5)]


def solve_preset(name="draft", bath=None):
    """``anisotropic.solve(scene, name)`` on paper_default, or with the bath temperatures
    ``bath`` (a pair; True: (1.5, 0.5)): CPU time, the stage table and the scalars, with their
    errors against the reference (a bath: ``BATH_REFERENCES``, if stored; paper_default: the
    radial solver's fine preset; T relative, a2 absolute) and error / bar."""
    import json

    sc = load_scene("paper_default")
    if bath is True:
        bath = (1.5, 0.5)
    if bath:
        bath = tuple(float(x) for x in bath)
        sc = sc.with_fields({"bath.temperature": list(bath)})
    t0 = time.process_time()
    ds = an.solve(sc, name)
    total = time.process_time() - t0
    print(f"preset {name}, {f'bath {list(bath)}' if bath else 'paper_default'}: status "
          f"{int(ds['status'])} ({ds.attrs.get('message', '')})")
    print("| stage | operator calls | CPU s |")
    print("|---|---|---|")
    for stage, calls, t in json.loads(ds.attrs["stages"]):
        print(f"| {stage} | {calls} | {'' if t is None else f'{t:.2f}'} |")
    print(f"total CPU time of anisotropic.solve: {total:.1f} s")
    fmt = {"float": "{:.3e}".format}
    for k in ("temperature_axis", "a2"):
        print(f"{k} = {np.array2string(ds[k].values.ravel(), precision=10)} +- "
              f"{np.array2string(ds[k + '_error'].values.ravel(), formatter=fmt)}")
    if bath:
        if bath not in BATH_REFERENCES:
            return
        ref = {k: np.array(v) for k, v in BATH_REFERENCES[bath].items()}
    else:
        from kinetic.methods.grid import solve as radial_solve
        r = radial_solve(sc, "fine")
        ref = {"temperature": r.temperature.values, "a2": r.a2.values}
    fmt = {"float": "{:.1e}".format}
    for k, v in ref.items():
        x, e = ds[k].values.ravel(), ds[k + "_error"].values.ravel()
        scale = 1.0 if k == "a2" else np.abs(v)
        print(f"{k}: error {np.array2string((x - v) / scale, formatter=fmt)}, bar "
              f"{np.array2string(e / scale, formatter=fmt)}, |error| / bar "
              f"{np.array2string(np.abs(x - v) / e, precision=2)}"
              f" ({'absolute' if k == 'a2' else 'relative'}, against "
              f"{'the Cartesian reference' if bath else 'the radial fine preset'})")


if __name__ == "__main__":
    from threadpoolctl import threadpool_limits

    # one BLAS thread, as in ``anisotropic.solve``: SuperLU's multithreaded BLAS inflated the
    # CPU time of the 64 x 64 stage (5.7 s against 0.11 s for the same factorisations)
    threadpool_limits(limits=1, user_api="blas")
    if "--preset" in sys.argv:
        i = sys.argv.index("--preset")
        arg = sys.argv[i + 1] if len(sys.argv) > i + 1 and not sys.argv[i + 1].startswith("--") \
            else "draft"
        bath = None
        if "--bath" in sys.argv:
            j = sys.argv.index("--bath")
            bath = (tuple(float(x) for x in sys.argv[j + 1].split(","))
                    if len(sys.argv) > j + 1 and not sys.argv[j + 1].startswith("--") else True)
        solve_preset(arg, bath)
    elif "--solve-only" in sys.argv:
        solve_64(load_scene("paper_default"),
                 "draft" if "--draft-pipeline" in sys.argv else "defect")
    else:
        main(quick="--quick" in sys.argv)
