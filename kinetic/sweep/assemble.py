"""Assembly of a sweep's point files into one dataset with the sweep axes as coordinates.

``assemble`` is longer than 80 lines because it fills every variable of every method at once
from the point files (one pass over the files); it is the next piece to split (it should reuse
:func:`kinetic.compare.stack_methods` per point).
"""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .model import Sweep, point_seed

__all__ = ["assemble"]


def assemble(sw: Sweep, tasks: list) -> xr.Dataset:
    """Read the point files of ``tasks`` into one dataset with the sweep axes as coordinates
    (missing files count as failed with message "not computed")."""
    from ..compare import COMMON, STACK_DIMS, uncertainty
    from ..dataset import STATUS_FAILED, open_dataset, set_var

    methods = list(sw.methods)
    shape = sw.shape
    P = sw.n_points
    results: dict = {}
    for t in tasks:
        try:
            results[(t["index"], t["method"])] = open_dataset(t["path"])
        except (OSError, ValueError, KeyError):
            pass
    proto: dict = {}   # var -> (dims, attrs, shape, dtype)
    for ds in results.values():
        for v in ds.data_vars:
            if v in proto or v in ("mass", "diameter", "density", "concentration"):
                continue
            if set(ds[v].dims) <= STACK_DIMS and not (v.endswith("_stderr") and v[:-7] in COMMON):
                proto[v] = (ds[v].dims, dict(ds[v].attrs), ds[v].shape, ds[v].dtype)
    data = {}
    for v, (dims, attrs, vshape, dtype) in proto.items():
        integer = np.issubdtype(dtype, np.integer)
        arr = np.full((len(methods), P) + vshape, -1 if integer else np.nan,
                      dtype=dtype if integer else float)
        data[v] = arr
    for v in COMMON:
        if v in proto:
            data[f"{v}_stderr"] = np.full((len(methods), P) + proto[v][2], np.nan)
    status = np.full((len(methods), P), STATUS_FAILED, dtype=np.int8)
    message = np.full((len(methods), P), "not computed", dtype=object)
    for (i, m), ds in results.items():
        k = methods.index(m)
        for v in proto:
            if v in ds and ds[v].shape == proto[v][2]:
                data[v][k, i] = ds[v].values
        for v in COMMON:
            if v in proto and v in ds:
                data[f"{v}_stderr"][k, i] = uncertainty(ds, v)
        status[k, i] = int(ds["status"].values) if "status" in ds else STATUS_FAILED
        message[k, i] = str(ds.attrs.get("message", ""))
    data.pop("status", None)
    # species parameters per point (from the scenes; no method dimension)
    scenes = [sw.point_scene(i) for i in range(P)]
    if sw.mode == "list":
        pdims: tuple = ("point",)
    else:
        pdims = tuple(a.name for a in sw.axes)
    out = xr.Dataset()
    if sw.mode == "list":
        out.coords["point"] = ("point", np.arange(P))
        out["point"].attrs = {"long_name": "sweep point index", "units": "1"}
        for a in sw.axes:
            out.coords[a.name] = ("point", np.asarray(a.values))
            out[a.name].attrs = {"long_name": a.long_name, "units": a.units, "path": a.path}
    else:
        for a in sw.axes:
            out.coords[a.name] = (a.name, np.asarray(a.values))
            out[a.name].attrs = {"long_name": a.long_name, "units": a.units, "path": a.path}
    for c in ("c_bin", "w_bin", "c_tail", "c_bin_bounds", "w_bin_bounds"):
        for ds in results.values():
            if c in ds.coords:
                out.coords[c] = ds[c]
                break
    out.coords["species"] = ("species", list(sw.base.names))
    out["species"].attrs = {"long_name": "species name", "units": "1"}
    multi = len(methods) > 1
    if multi:
        out.coords["method"] = ("method", methods)
        out["method"].attrs = {"long_name": "computation method", "units": "1"}

    def put(name, arr, vdims, attrs):
        arr = arr.reshape((len(methods),) + shape + arr.shape[2:])
        dims = ("method",) + pdims + tuple(vdims)
        if not multi:
            arr, dims = arr[0], dims[1:]
        set_var(out, name, dims, arr, **attrs)

    for v, arr in data.items():
        if v.endswith("_stderr") and v[:-7] in COMMON:
            put(v, arr, proto[v[:-7]][0], {"comment": "one-sigma uncertainty per method; see "
                                                      "global attribute stderr_source"})
        else:
            put(v, arr, proto[v][0], proto[v][1])
    put("status", status, (), {})
    put("message", message.astype(str), (), {"long_name": "solver message", "units": "1"})
    for name, prop in (("mass", "masses"), ("diameter", "diameters"), ("density", "densities"),
                       ("concentration", "concentrations")):
        arr = np.array([getattr(s, prop) for s in scenes])
        set_var(out, name, pdims + ("species",), arr.reshape(shape + arr.shape[1:]))
    set_var(out, "point_seed", pdims, np.array([point_seed(sw.seed, i) for i in range(P)],
                                               dtype=np.int64).reshape(shape),
            long_name="per-point seed (SeedSequence(sweep seed, spawn_key=(index,)))")
    from ..dataset import provenance
    from ..methods import METHODS
    out.attrs.update({"Conventions": "CF-1.8", "method": "sweep", "methods": ",".join(methods),
                      "sweep_name": sw.name, "sweep_description": sw.description,
                      "sweep_mode": sw.mode, "sweep_seed": int(sw.seed), "preset": sw.preset,
                      "sweep_axes": json.dumps([{"name": a.name, "path": a.path,
                                                 "values": list(a.values)} for a in sw.axes]),
                      "scene": sw.base.to_json(), "scene_name": sw.base.name,
                      "dimension": int(sw.base.dimension), "bath_recipe": sw.base.bath.recipe,
                      "stderr_source": json.dumps({m: METHODS[m].uncertainty_text for m in methods}),
                      "dsmc_settings": json.dumps(sw.dsmc),
                      "message": f"{int((status == 2).sum())} of {status.size} tasks failed"})
    out.attrs.update(provenance())
    return out
