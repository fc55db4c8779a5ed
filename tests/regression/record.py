"""Record the numbers of every built-in scene, to pin them across refactorings.

    python tests/regression/record.py [OUT.json]

For each built-in scene: the Maxwellian closure, the grid solver at the ``quick`` and
``standard`` presets, and a short homogeneous DSMC run with a fixed seed.  Every numeric data
variable of the output dataset is stored (arrays flattened, NaN as null) except timings.
``tests/test_regression.py`` recomputes them and compares.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
#: short DSMC run: particles, simulated time in mean free times, seed
DSMC_RUN = {"particles": 2000, "time_mft": 40.0, "seed": 7}
SKIP = {"wall_time", "cpu_time", "threads"}


def numbers(ds) -> dict:
    """Numeric data variables of ``ds`` as plain lists (NaN -> None), timings left out."""
    out = {}
    for name in sorted(ds.data_vars):
        if name in SKIP or ds[name].dtype.kind not in "fiub":
            continue
        vals = np.asarray(ds[name].values, dtype=float).ravel()
        out[name] = [None if not math.isfinite(v) else float(v) for v in vals]
    return out


def compute(name: str, method: str):
    """The dataset of ``method`` ("closure", "grid_quick", "grid_standard", "dsmc") on a
    built-in scene, through the project's front door."""
    from kinetic import load_scene
    scene = load_scene(name)
    try:
        from kinetic.api import solve
    except ImportError:  # before the front door existed
        solve = None
    if method == "closure":
        if solve:
            return solve(scene, method="closure")
        from kinetic.closure_output import closure_dataset
        return closure_dataset(scene)
    if method.startswith("grid_"):
        preset = method.split("_", 1)[1]
        if solve:
            return solve(scene, method="grid", preset=preset)
        from kinetic.methods.grid import solve as grid_solve
        return grid_solve(scene, preset=preset)
    t = DSMC_RUN["time_mft"] * scene.mean_free_time()
    kw = dict(particles=DSMC_RUN["particles"], time=t, seed=DSMC_RUN["seed"], progress=False)
    if solve:
        return solve(scene, method="dsmc", **kw)
    from dsmc_check.homogeneous import run
    return run(scene, **kw)


METHODS = ("closure", "grid_quick", "grid_standard", "dsmc")


def record(out: Path) -> dict:
    from kinetic.scene import builtin_scenes
    table = {}
    for name in builtin_scenes():
        for method in METHODS:
            try:
                ds = compute(name, method)
            except Exception as exc:  # noqa: BLE001 - a refused scene is recorded as such
                table[f"{name}/{method}"] = {"error": type(exc).__name__}
                continue
            table[f"{name}/{method}"] = numbers(ds)
            print(f"{name}/{method}: {len(table[f'{name}/{method}'])} variables", flush=True)
    out.write_text(json.dumps(table, indent=1, sort_keys=True))
    return table


if __name__ == "__main__":
    record(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "baseline.json")
