"""Assembly of a sweep's point results into one dataset with the sweep axes as coordinates.

Every point's methods are stacked by :func:`kinetic.compare.stack_methods` (``method``
dimension, fills for what a method lacks, uncertainties harmonised into ``<name>_stderr``);
the points are then concatenated and reshaped onto the sweep axes.  Kept: the variables whose
other dims are among species/c_bin/w_bin/c_tail (not the comparison's ``_z`` and
``_closure_deviation``), ``status`` and ``message`` per point and method, the species' scene
parameters per point and ``point_seed``.
"""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .model import Sweep, point_seed

__all__ = ["assemble"]

_SCENE_VARS = {"mass": "masses", "diameter": "diameters", "density": "densities",
               "concentration": "concentrations"}


def _point(sw, i, found: dict):
    """Point ``i`` stacked over the sweep's methods (a missing result counts as failed)."""
    from ..api import failed_dataset
    from ..compare import COMMON, STACK_DIMS, stack_methods
    missing = [m for m in sw.methods if m not in found]
    scene = sw.point_scene(i) if missing else None
    dss = {m: found[m] if m in found else failed_dataset(scene, m, "not computed")
           for m in sw.methods}
    st = stack_methods(dss)
    drop = {f"{v}_{s}" for v in COMMON for s in ("z", "closure_deviation")} | set(_SCENE_VARS)
    keep = [v for v in st.data_vars if v not in drop and set(st[v].dims) <= STACK_DIMS | {"method"}]
    st = st[keep]
    st["message"] = ("method", [str(dss[m].attrs.get("message", "")) for m in sw.methods])
    return st


def assemble(sw: Sweep, tasks: list, results: dict | None = None) -> xr.Dataset:
    """One dataset of the results of ``tasks``: ``results[(index, method)]`` (datasets in
    memory) or else the task's point file (missing ones count as failed, "not computed")."""
    from ..dataset import STATUS_FAILED, open_dataset, provenance, set_var
    found: dict = {}
    for t in tasks:
        ds = (results or {}).get((t["index"], t["method"]))
        try:
            ds = ds if ds is not None else open_dataset(t["path"])
        except (OSError, ValueError, KeyError):
            continue
        found.setdefault(t["index"], {})[t["method"]] = ds
    points = [_point(sw, i, found.get(i, {})) for i in range(sw.n_points)]
    names = list(dict.fromkeys(v for p in points for v in p.data_vars))
    fill = {v: STATUS_FAILED if v == "status" else -1 if np.issubdtype(
        next(p[v].dtype for p in points if v in p), np.integer) else np.nan for v in names}
    fill["message"] = "not computed"
    stack = xr.concat(points, dim="point", data_vars="all", coords="minimal", compat="override",
                      join="outer", fill_value=fill)
    multi, shape = len(sw.methods) > 1, sw.shape
    pdims = ("point",) if sw.mode == "list" else tuple(a.name for a in sw.axes)
    out = xr.Dataset(coords={c: stack[c] for c in stack.coords
                             if not {"method", "point"} & set(stack[c].dims)})
    if multi:
        out.coords["method"] = stack["method"]
    if sw.mode == "list":
        out.coords["point"] = ("point", np.arange(sw.n_points), {"long_name": "sweep point index",
                                                                   "units": "1"})
    for a in sw.axes:
        out.coords[a.name] = (pdims[0] if sw.mode == "list" else a.name, np.asarray(a.values),
                              {"long_name": a.long_name, "units": a.units, "path": a.path})
    for v in names:
        var = stack[v].transpose("method", "point", ...)
        arr = var.values.reshape((len(sw.methods),) + shape + var.shape[2:])
        dims = ("method",) + pdims + var.dims[2:]
        arr, dims = (arr, dims) if multi else (arr[0], dims[1:])
        set_var(out, v, dims, arr.astype(str) if v == "message" else arr, **var.attrs)
    scenes = [sw.point_scene(i) for i in range(sw.n_points)]
    for name, prop in _SCENE_VARS.items():
        arr = np.array([getattr(s, prop) for s in scenes])
        set_var(out, name, pdims + ("species",), arr.reshape(shape + arr.shape[1:]))
    set_var(out, "point_seed", pdims, np.array([point_seed(sw.seed, i) for i in range(
        sw.n_points)], dtype=np.int64).reshape(shape),
        long_name="per-point seed (SeedSequence(sweep seed, spawn_key=(index,)))")
    out.attrs.update(_attrs(sw, stack["status"].values))
    out.attrs.update(provenance())
    return out


def _attrs(sw: Sweep, status) -> dict:
    from ..methods import METHODS
    return {"Conventions": "CF-1.8", "method": "sweep", "methods": ",".join(sw.methods),
            "sweep_name": sw.name, "sweep_description": sw.description, "sweep_mode": sw.mode,
            "sweep_seed": int(sw.seed), "preset": sw.preset, "sweep_axes": json.dumps(
                [{"name": a.name, "path": a.path, "values": list(a.values)} for a in sw.axes]),
            "scene": sw.base.to_json(), "scene_name": sw.base.name,
            "dimension": int(sw.base.dimension), "bath_recipe": sw.base.bath.recipe,
            "stderr_source": json.dumps({m: METHODS[m].uncertainty_text for m in sw.methods}),
            "dsmc_settings": json.dumps(sw.dsmc),
            "message": f"{int((status == 2).sum())} of {status.size} tasks failed"}
