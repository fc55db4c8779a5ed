"""Assembly of a sweep's point results into one dataset with the sweep axes as coordinates.

Each point's methods are stacked as :func:`kinetic.compare.stack_methods` stacks them (the
same code, :func:`kinetic.compare.stack_arrays`: ``method`` dimension, fills for what a method
lacks, uncertainties harmonised into ``<name>_stderr``); the points are laid out on the sweep
axes, with ``status`` and ``message`` per point and method, the species' scene parameters per
point and ``point_seed``.
"""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .model import Sweep, point_seed

__all__ = ["assemble"]

_SCENE_VARS = {"mass": "masses", "diameter": "diameters", "density": "densities",
               "concentration": "concentrations"}


def _load(tasks, results) -> dict:
    """index -> {method: dataset} from ``results`` or the point files (unreadable: left out)."""
    from ..dataset import open_dataset
    found: dict = {}
    for t in tasks:
        ds = (results or {}).get((t["index"], t["method"]))
        try:
            ds = ds if ds is not None else open_dataset(t["path"])
        except (OSError, ValueError, KeyError):
            continue
        found.setdefault(t["index"], {})[t["method"]] = ds
    return found


def _fill(values, methods, P, fills: dict) -> dict:
    """name -> (dims, array(method, point, ...), attrs) from per-point stacks, pre-filled."""
    from ..dataset import STATUS_FAILED
    out: dict = {}
    for i, (present, arrays) in values.items():
        for v, (dims, vals, attrs) in arrays.items():
            if v not in out:
                fill = STATUS_FAILED if v == "status" else fills.get(vals.dtype.kind, np.nan)
                dtype = vals.dtype if vals.dtype.kind in "iu" else float
                out[v] = (dims, np.full((len(methods), P) + vals.shape[1:], fill, dtype), attrs)
            if out[v][1].shape[2:] == vals.shape[1:]:
                out[v][1][[methods.index(m) for m in present], i] = vals
    return out


def assemble(sw: Sweep, tasks: list, results: dict | None = None) -> xr.Dataset:
    """One dataset of the results of ``tasks``: ``results[(index, method)]`` (datasets in
    memory) or else the task's point file (missing ones count as failed, "not computed")."""
    from ..compare import COMMON, stack_arrays
    from ..dataset import STATUS_FAILED, provenance, set_var
    methods, P, shape = list(sw.methods), sw.n_points, sw.shape
    found = _load(tasks, results)
    data = _fill({i: (list(f), stack_arrays(f)) for i, f in found.items()}, methods, P,
                 {"i": -1, "u": -1})
    data = dict(sorted(data.items(), key=lambda kv: kv[0].endswith("_stderr")
                       and kv[0][:-7] in COMMON))   # stable: the harmonised errors last
    status = data.pop("status", (None, np.full((len(methods), P), STATUS_FAILED)))[1]
    data["status"] = (("method",), status, {})
    message = np.array([[str(found.get(i, {})[m].attrs.get("message", "")) if m in found.get(
        i, {}) else "not computed" for i in range(P)] for m in methods])
    pdims = ("point",) if sw.mode == "list" else tuple(a.name for a in sw.axes)
    out = xr.Dataset()
    coord_src = [ds for f in found.values() for ds in f.values()]
    for c in ("c_bin", "w_bin", "c_tail", "c_bin_bounds", "w_bin_bounds"):
        src = next((ds[c] for ds in coord_src if c in ds.coords), None)
        if src is not None:
            out.coords[c] = src
    out.coords["species"] = ("species", list(sw.base.names),
                             {"long_name": "species name", "units": "1"})
    multi = len(methods) > 1
    if multi:
        out.coords["method"] = ("method", methods, {"long_name": "computation method",
                                                    "units": "1"})
    if sw.mode == "list":
        out.coords["point"] = ("point", np.arange(P), {"long_name": "sweep point index",
                                                       "units": "1"})
    for a in sw.axes:
        out.coords[a.name] = (pdims[0] if sw.mode == "list" else a.name, _coord_values(a),
                              {"long_name": a.long_name, "units": a.units, "path": a.path})

    def put(name, dims, arr, attrs):
        arr = arr.reshape((len(methods),) + shape + arr.shape[2:])
        dims = ("method",) + pdims + tuple(dims[1:])
        set_var(out, name, dims[int(not multi):], arr if multi else arr[0], **attrs)

    for v, (dims, arr, attrs) in data.items():
        put(v, dims, arr, attrs)
    put("message", ("method",), message, {"long_name": "solver message", "units": "1"})
    scenes = [sw.point_scene(i) for i in range(P)]
    for name, prop in _SCENE_VARS.items():
        arr = np.array([getattr(s, prop) for s in scenes])
        set_var(out, name, pdims + ("species",), arr.reshape(shape + arr.shape[1:]))
    set_var(out, "point_seed", pdims, np.array([point_seed(sw.seed, i) for i in range(P)],
                                               dtype=np.int64).reshape(shape),
            long_name="per-point seed (SeedSequence(sweep seed, spawn_key=(index,)))")
    out.attrs.update(_attrs(sw, status))
    out.attrs.update(provenance())
    return out


def _coord_values(axis) -> np.ndarray:
    """The coordinate of an axis: its values; for an axis over a whole scene table (values are
    tables, e.g. ``path = "space.bottom_wall"``), the values of the one key that differs
    between them (e.g. the wall's frequency), else each table as JSON text."""
    vals = list(axis.values)
    if not all(isinstance(v, dict) for v in vals):
        return np.asarray(vals)
    keys = sorted({k for v in vals for k in v})
    varying = [k for k in keys if len({json.dumps(v.get(k)) for v in vals}) > 1]
    if len(varying) == 1 and all(isinstance(v.get(varying[0]), (int, float)) for v in vals):
        return np.asarray([v[varying[0]] for v in vals], dtype=float)
    return np.asarray([json.dumps(v, sort_keys=True) for v in vals])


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
