"""Benchmark: a constant force along z on one species of ``spheres_3d`` (d = 3), solved on the
axisymmetric grids, against the homogeneous DSMC of the same scene.

    python tests/benchmarks/axisymmetric_force.py [preset] [forces] [particles] [mft]

e.g. ``python tests/benchmarks/axisymmetric_force.py standard 0.05,0.1,0.5 40000 1000``.
Scene: ``spheres_3d`` (m = 0.5 and 5, recipe 2, beta = 0.1, alpha = 0.5) with
``species[0].force = [0, 0, F]`` on the light species for every F of ``forces``. Per F:

* the grid (``axisymmetric.solve`` at ``preset``) and the DSMC (``particles`` for ``mft`` mean
  free times, seed 1) with their errors (grid: Richardson change and refined quadrature; DSMC:
  batch-means standard errors);
* table rows T_par (DSMC T_z), T_perp (DSMC mean of T_x and T_y), the drift along z, the DSMC's
  drift across (the grid's is 0 by symmetry) and a2 per species: grid +- error, DSMC +- error,
  z = (grid - DSMC) / hypot(errors); a row fails with |z| >= 3;
* the mobility u_i / F of both species (the heavy one's is its drag by the light one) against
  the closure's linear response (``axisymmetric.closure_mobility`` at the closure
  temperatures), with the relative difference; below the table the small-force limit of the
  grid's mobility, mu(F1) + (mu(F1) - mu(F2)) F1^2 / (F2^2 - F1^2) from the two smallest
  forces (the mobility is even in F), against the closure.

Times are CPU times of this process (time.process_time; run with NUMBA_NUM_THREADS=1).
"""
import sys
import time

import numpy as np

from kinetic import axisymmetric as ax
from kinetic.scene import load_scene


def _pm(v, e):
    return f"{v:+.5f} +- {e:.5f}"


def forced_scene(force, base="spheres_3d"):
    """``base`` with the constant force (0, 0, ``force``) on species 0."""
    return load_scene(base).with_field("species[0].force", [0.0, 0.0, float(force)])


def comparison_rows(scene, grid, mc):
    """(name, species, grid value, grid error, DSMC value, DSMC error) for T_par, T_perp, the
    parallel and perpendicular drift and a2 (DSMC axes x, y, z; z the grid's parallel axis)."""
    Tg, Tge = grid["temperature_axis"].values, grid["temperature_axis_error"].values
    ug, uge = grid["drift_velocity"].values, grid["drift_velocity_error"].values
    Tm, Tme = mc["temperature_axis"].values, mc["temperature_axis_stderr"].values
    um, ume = mc["drift_velocity"].values, mc["drift_velocity_stderr"].values
    rows = []
    for i, nm in enumerate(scene.names):
        rows += [("T_par", nm, Tg[i, 0], Tge[i, 0], Tm[i, 2], Tme[i, 2]),
                 ("T_perp", nm, Tg[i, 1], Tge[i, 1], 0.5 * (Tm[i, 0] + Tm[i, 1]),
                  0.5 * np.hypot(Tme[i, 0], Tme[i, 1])),
                 ("u_par", nm, ug[i, 0], uge[i, 0], um[i, 2], ume[i, 2]),
                 ("u_perp", nm, 0.0, 0.0, 0.5 * (um[i, 0] + um[i, 1]),
                  0.5 * np.hypot(ume[i, 0], ume[i, 1])),
                 ("a2", nm, grid["a2"].values[i], grid["a2_error"].values[i],
                  mc["a2"].values[i], mc["a2_stderr"].values[i])]
    return rows


def z_score(a, ea, b, eb):
    return (a - b) / max(np.hypot(ea, eb), 1e-300)


def closure_reference(scene):
    """The closure's linear-response mobility matrix M (u = M F) at the closure temperatures."""
    drv = ax.driving(scene)
    theta, _ = ax.start_state(scene, drv)
    return ax.closure_mobility(scene, theta.mean(1), drv)


def main(preset="standard", forces=(0.05, 0.1, 0.5), particles=40000, mft=1000.0):
    from dsmc_check import homogeneous

    base = load_scene("spheres_3d")
    M = closure_reference(forced_scene(forces[0]))
    print(f"# spheres_3d, force (0, 0, F) on species '{base.names[0]}', grid preset {preset}, "
          f"DSMC {particles} particles x {mft:g} mean free times")
    print(f"# closure linear-response mobility u_i / F_0: {np.round(M[:, 0], 5).tolist()}")
    print("    F  quantity species  grid                   DSMC                        z")
    mob = {}
    worst = 0.0
    for F in forces:
        sc = forced_scene(F)
        t0 = time.process_time()
        g = ax.solve(sc, preset=preset)
        tg = time.process_time() - t0
        t0 = time.process_time()
        mc = homogeneous.run(sc, particles=particles, time=mft * sc.mean_free_time(), seed=1,
                             progress=False)
        tm = time.process_time() - t0
        for name, nm, a, ea, b, eb in comparison_rows(sc, g, mc):
            z = z_score(a, ea, b, eb)
            worst = max(worst, abs(z))
            flag = "" if abs(z) < 3 else "  FAIL"
            print(f"{F:5.2f}  {name:8s} {nm:7s} {_pm(a, ea)}   {_pm(b, eb)}   {z:+6.2f}{flag}")
        ug, uge = g["drift_velocity"].values[:, 0], g["drift_velocity_error"].values[:, 0]
        um, ume = mc["drift_velocity"].values[:, 2], mc["drift_velocity_stderr"].values[:, 2]
        mob[F] = ug / F
        for i, nm in enumerate(sc.names):
            print(f"{F:5.2f}  mobility {nm:7s} {_pm(ug[i] / F, uge[i] / F)}   "
                  f"{_pm(um[i] / F, ume[i] / F)}   closure {M[i, 0]:.5f}, grid / closure - 1 = "
                  f"{ug[i] / F / M[i, 0] - 1:+.4f}")
        print(f"{F:5.2f}  cpu_s    grid {tg:.1f} ({int(g['iterations'])} operator calls), "
              f"DSMC {tm:.1f}; grid status {g.attrs.get('status', '')!s}")
        sys.stdout.flush()
    if len(forces) >= 2:
        f1, f2 = sorted(forces)[:2]
        mu0 = mob[f1] + (mob[f1] - mob[f2]) * f1 ** 2 / (f2 ** 2 - f1 ** 2)
        for i, nm in enumerate(base.names):
            print(f"# F -> 0 ({f1:g}, {f2:g}): grid mobility {nm} {mu0[i]:.5f}, closure "
                  f"{M[i, 0]:.5f}, grid / closure - 1 = {mu0[i] / M[i, 0] - 1:+.4f}")
    print(f"# largest |z| = {worst:.2f}")
    return worst


if __name__ == "__main__":
    pre = sys.argv[1] if len(sys.argv) > 1 else "standard"
    fs = tuple(float(x) for x in sys.argv[2].split(",")) if len(sys.argv) > 2 else \
        (0.05, 0.1, 0.5)
    npart = int(sys.argv[3]) if len(sys.argv) > 3 else 40000
    t_mft = float(sys.argv[4]) if len(sys.argv) > 4 else 1000.0
    main(pre, fs, npart, t_mft)
