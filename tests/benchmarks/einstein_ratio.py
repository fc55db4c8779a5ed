"""Benchmark: the granular Einstein ratio E_i = mu_i T_i / D_i^self against the restitution.

    python tests/benchmarks/einstein_ratio.py [preset] [alphas] [time]

e.g. ``python tests/benchmarks/einstein_ratio.py quick 1.0,0.9,0.7,0.5,0.2 2000``. Scene: the
mass ratio and bath of ``paper_default`` (m = 0.5 and 5, recipe 2, beta = 0.1, tau_c = 0.16,
2-D) at each restitution alpha. Per row (dsmc_check.diffusion.einstein_row):

* D_i^self and T_i: Green-Kubo integral of the DSMC velocity autocorrelation, 2000 particles
  for ``time`` (batch-means errors), cut at ``max_lag`` (``tail`` = VACF there / VACF(0));
* the tagged-particle mobility mu_i: Cartesian grid (``preset``) of the scene split into halves
  pulled by +-F, at F = 0.01 and 0.1 (x sqrt(min T_i)): their ratio is the linearity check
  (the work of the force heats the gas by about F^2 mu / (d beta), 0.5 % at F = 0.1 with
  beta = 0.1); the DSMC of the same scene at the larger force (4000 particles for 2 x ``time``;
  its error treats the two halves as independent, an upper bound); the closure's Maxwellian
  mutual friction;
* E_grid (grid mobility at the small force), E_dsmc (DSMC mobility), E_closure.

The key check is alpha = 1: E = 1 exactly (fluctuation-dissipation with the bath). Times are
CPU times of this process (time.process_time; run with NUMBA_NUM_THREADS=1).
"""
import sys
import time

import numpy as np

from dsmc_check.diffusion import einstein_row
from kinetic.scene import load_scene


def _pm(v, e, digits=4):
    return f"{v:.{digits}f} +- {e:.{digits}f}"


def main(preset="quick", alphas=(1.0, 0.9, 0.7, 0.5, 0.2), t_run=2000.0):
    base = load_scene("paper_default")
    names = base.names
    print(f"# Einstein ratio, paper_default masses {base.masses.tolist()}, preset {preset}, "
          f"DSMC time {t_run:g}")
    head = ("alpha species   T_i                D_self              mu_grid(F1)         "
            "mu_grid(F2)/mu(F1)-1  mu_dsmc(F2)         mu_closure  E_grid             "
            "E_dsmc             E_closure  tail     cpu_s")
    print(head)
    for a in alphas:
        t0 = time.process_time()
        r = einstein_row(base.with_fields({"collisions.restitution": float(a)}), preset=preset,
                         time=t_run, mobility_time=2 * t_run)
        cpu = time.process_time() - t0
        for i, nm in enumerate(names):
            T, Te = r["temperature"][0][i], r["temperature"][1][i]
            D, De = r["diffusion"][0][i], r["diffusion"][1][i]
            g, ge = r["grid"][0][0][i], r["grid"][0][1][i]
            md, mde = r["dsmc"][0][i], r["dsmc"][1][i]
            eg, ege = r["E_grid"][0][i], r["E_grid"][1][i]
            ed, ede = r["E_dsmc"][0][i], r["E_dsmc"][1][i]
            print(f"{a:5.2f} {nm:8s} {_pm(T, Te)}  {_pm(D, De)}  {_pm(g, ge)}  "
                  f"{r['linearity'][i]:+.2e}            {_pm(md, mde)}  {r['closure'][i]:.4f}"
                  f"      {_pm(eg, ege)}  {_pm(ed, ede)}  "
                  f"{r['E_closure'][0][i]:.4f}     {r['tail'][i]:+.1e}  {cpu:.0f}")
        for m in r["messages"]:
            print(f"      note: {m}")
        z = (r["E_grid"][0] - 1.0) / r["E_grid"][1]
        if a == 1.0:
            print(f"      elastic check: (E_grid - 1) / error = {np.round(z, 2).tolist()}, "
                  f"(E_dsmc - 1) / error = "
                  f"{np.round((r['E_dsmc'][0] - 1) / r['E_dsmc'][1], 2).tolist()}")
        sys.stdout.flush()


if __name__ == "__main__":
    pre = sys.argv[1] if len(sys.argv) > 1 else "quick"
    al = tuple(float(x) for x in sys.argv[2].split(",")) if len(sys.argv) > 2 else \
        (1.0, 0.9, 0.7, 0.5, 0.2)
    tr = float(sys.argv[3]) if len(sys.argv) > 3 else 2000.0
    main(pre, al, tr)
