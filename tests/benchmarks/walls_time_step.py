"""Time-step and cell-size sensitivity of the walled box (paper_wall_thermal, both rules).

Pooled T_1/T_2 (all heights) and the bulk T_1/T_2 (1 <= y < 6), the centre-of-mass heights and the
peak area fraction, against dt and the cell height, with batch-means errors.

    python tests/benchmarks/walls_time_step.py [--quick]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from kinetic.scene import load_scene  # noqa: E402
from walls_paper import run, weighted_ratio, with_rule  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    kw = dict(particles=1000, time=60.0 if a.quick else 150.0, burn_in=40.0, bins=16,
              bin_ratio=6.0)
    print("| rule | dt | cell height | T_1/T_2 pooled | T_1/T_2 bulk | <y>_1 | <y>_2 "
          "| peak area fraction | wall-clock s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for rule in ("hard_sphere", "fixed_rate"):
        sc = with_rule(load_scene("paper_wall_thermal"), rule)
        for dt, ch in ((0.04, 0.25), (0.02, 0.25), (0.01, 0.25), (0.02, 0.125), (0.02, 0.5)):
            res = run(sc, dt=dt, cell_size=(1.0, ch), sample_every=max(1, int(0.2 / dt)), **kw)
            r, e = weighted_ratio(res)
            rb, eb = weighted_ratio(res, 1.0, 6.0)
            com = res["com"].mean(axis=0)
            af = res["profiles"]["density"].sum(axis=0).max() * math.pi / 4
            print(f"| {rule} | {dt} | {ch} | {r:.3f} +- {e:.3f} | {rb:.3f} +- {eb:.3f} "
                  f"| {com[0]:.3f} | {com[1]:.3f} | {af:.2f} | {res['_wall']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
