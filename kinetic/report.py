"""Short human summaries of results printed by the command line."""
from __future__ import annotations

import json

import numpy as np

__all__ = ["grid_report"]


def grid_report(ds, scene) -> str:
    """Summary of a grid result, with the closure for comparison (units: T in T_b)."""
    closure = json.loads(ds.attrs["closure_temperature"])
    lines = [f"scene {scene.name}: grid solver, preset {ds.attrs['preset']}, "
             f"status {int(ds['status'])} ({ds.attrs['message']})"]
    lines.append(f"  {'species':<10} {'T_i/T_b':>12} {'+-':>8} {'closure':>10} {'a2':>10} "
                 f"{'+-':>8} {'a3':>10}")
    for k, name in enumerate(scene.names):
        lines.append(f"  {name:<10} {float(ds.temperature[k]):12.7f} "
                     f"{float(ds.temperature_error[k]):8.1e} {closure[k]:10.6f} "
                     f"{float(ds.a2[k]):10.6f} {float(ds.a2_error[k]):8.1e} {float(ds.a3[k]):10.6f}")
    if "temperature_ratio" in ds:
        lines.append(f"  T_1/T_2 = {float(ds.temperature_ratio):.7f} "
                     f"+- {float(ds.temperature_ratio_error):.1e}   (closure "
                     f"{closure[0] / closure[1]:.6f})")
    lines.append(f"  energy-balance residual {np.abs(ds.energy_residual.values).max():.1e}, "
                 f"v^4 residual {np.abs(ds.fourth_moment_residual.values).max():.1e}, "
                 f"mass residual {np.abs(ds.mass_residual.values).max():.1e}")
    lines.append(f"  {int(ds.iterations)} operator evaluations, wall time "
                 f"{float(ds.wall_time):.2f} s")
    return "\n".join(lines)
