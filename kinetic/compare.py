"""Closure, grid solver and DSMC side by side on one scene (``kinetic compare``).

    compare(scene, methods=("closure", "grid", "dsmc"), preset="standard", particles=None,
            time=None, seed=None) -> xarray.Dataset

The result has a ``method`` dimension for every variable the methods share whose other dims are
among ``species``, ``c_bin``, ``w_bin``, ``c_tail`` (temperature, temperature_ratio, a2, a3,
cooling_rate, speed_pdf, component_pdf, tail diagnostics, status, wall_time, ...; nan where a
method does not provide it), so the DSMC histograms (``speed_pdf``, ``component_pdf``, and its raw
``speed_counts``/``component_counts``) sit next to the grid solver's pdfs on the same bins.  The
grid's radial ``f(species, node)`` and the DSMC's time series ``temperature_t(t, species)`` are kept
without the method dimension.

Uncertainties: for ``temperature``, ``temperature_ratio``, ``a2``, ``a3`` and ``cooling_rate`` the
variable ``<name>_stderr`` (method, ...) is the one-sigma uncertainty used in the comparison:

* grid: the Richardson-correction error estimate ``<name>_error`` (combined in quadrature with
  the lattice-randomisation spread ``<name>_stderr`` when the preset computes one),
* dsmc: the batch-means standard error ``<name>_stderr``,
* closure: nan (a model, no error estimate).

The grid's native ``<name>_error`` is kept as well.  The attribute ``stderr_source`` (JSON) says
which for every method.  ``z = (grid - dsmc) / sqrt(se_grid^2 + se_dsmc^2)`` is stored as
``<name>_z``; ``(closure - grid) / grid`` in percent as ``<name>_closure_deviation``.
"""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .api import solve_or_fail
from .methods import METHODS, applicable

__all__ = ["COMMON", "compare", "stack_methods", "stack_arrays", "format_table", "uncertainty"]

COMMON = ("temperature", "temperature_ratio", "a2", "a3", "cooling_rate")
STACK_DIMS = {"species", "c_bin", "w_bin", "c_tail"}
_SCENE_VARS = ("mass", "diameter", "density", "concentration")
def uncertainty(ds: xr.Dataset, name: str) -> np.ndarray:
    """One-sigma uncertainty of variable ``name`` in a single-method dataset (see module doc)."""
    shape = np.shape(ds[name].values) if name in ds else ()
    method = METHODS.get(ds.attrs.get("method", ""))
    parts = [np.asarray(ds[name + suffix].values, float) for suffix in
             (method.uncertainty if method else ()) if name + suffix in ds]
    if parts:
        return np.sqrt(sum(p ** 2 for p in parts))
    return np.full(shape, np.nan)


def _var_names(results: dict) -> list:
    names: list[str] = []
    for ds in results.values():
        for v in ds.data_vars:
            if v not in names and v not in _SCENE_VARS:
                names.append(v)
    return names


def _stacked(v: str, proto) -> bool:
    return set(proto.dims) <= STACK_DIMS and not (v.endswith("_stderr") and v[:-7] in COMMON)


def stack_arrays(results: dict) -> dict:
    """The stacking of :func:`stack_methods` on plain arrays: ``{name: (dims, values, attrs)}``
    with a leading ``method`` dimension (order of ``results``) for every variable whose dims are
    among species/c_bin/w_bin/c_tail (nan, or -1 for integer counts, or status failed, where a
    method lacks it), then the harmonised ``<name>_stderr`` of :data:`COMMON`."""
    from .dataset import STATUS_FAILED

    methods = list(results)
    out = {}
    for v in _var_names(results):
        proto = next(ds[v] for ds in results.values() if v in ds)
        if not _stacked(v, proto):
            continue
        integer = np.issubdtype(proto.dtype, np.integer)
        fill = -1 if integer else np.nan
        arrs = []
        for m in methods:
            ds = results[m]
            if v in ds and ds[v].dims == proto.dims:
                arrs.append(np.asarray(ds[v].values))
            elif v == "status":
                arrs.append(np.asarray(STATUS_FAILED, dtype=proto.dtype))
            else:
                arrs.append(np.full(proto.shape, fill, dtype=proto.dtype if integer else float))
        out[v] = (("method",) + proto.dims, np.stack(arrs), dict(proto.attrs))
    for v in COMMON:
        if v in out:
            dims, vals = out[v][0], out[v][1]
            se = np.stack([np.broadcast_to(uncertainty(results[m], v), vals.shape[1:])
                           for m in methods])
            out[f"{v}_stderr"] = (dims, se, {"comment": "one-sigma uncertainty per method; "
                                             "see global attribute stderr_source"})
    return out


def stack_methods(results: dict) -> xr.Dataset:
    """Combine single-method datasets ``{method: ds}`` into one with a ``method`` dimension.

    Variables with dims among species/c_bin/w_bin/c_tail are stacked (nan, or -1 for integer
    counts, where a method lacks them; :func:`stack_arrays`); uncertainties are harmonised into
    ``<name>_stderr`` (module docstring); other variables (``f`` on nodes, DSMC time series)
    are kept as they are from the first method providing them, with an attribute ``method``
    naming it.
    """
    from .dataset import set_var

    methods = list(results)
    first = next(iter(results.values()))
    out = xr.Dataset(coords={"method": ("method", methods)})
    out["method"].attrs = {"long_name": "computation method", "units": "1"}
    for c in ("species", "c_bin", "w_bin", "c_tail", "c_bin_bounds", "w_bin_bounds"):
        for ds in results.values():
            if c in ds.coords:
                out.coords[c] = ds[c]
                break
    for v in _SCENE_VARS:
        if v in first:
            out[v] = first[v]
    arrays = stack_arrays(results)
    for v in _var_names(results):
        if v.endswith("_stderr") and v[:-7] in COMMON:
            continue
        if v in arrays:
            dims, vals, attrs = arrays[v]
            out[v] = (dims, vals)
            out[v].attrs = attrs
        else:
            proto = next(ds[v] for ds in results.values() if v in ds)
            owner = next(m for m in methods if v in results[m])
            out[v] = proto
            out[v].attrs = dict(proto.attrs, method=owner)
    for v in COMMON:
        if f"{v}_stderr" in arrays:
            dims, se, attrs = arrays[f"{v}_stderr"]
            set_var(out, f"{v}_stderr", dims, se, **attrs)
    out.attrs.update({k: val for k, val in first.attrs.items()
                      if k not in ("method", "message")})
    out.attrs["method"] = "compare"
    out.attrs["methods"] = ",".join(methods)
    out.attrs["stderr_source"] = json.dumps({m: METHODS[m].uncertainty_text for m in methods
                                             if m in METHODS})
    out.attrs["message"] = " | ".join(f"{m}: {results[m].attrs.get('message', '')}"
                                      for m in methods if results[m].attrs.get("message"))
    for m in methods:
        keep = {k: val for k, val in results[m].attrs.items()
                if k not in ("scene", "Conventions", "library_versions", "created")}
        out.attrs[f"{m}_attrs"] = json.dumps(keep, default=str, sort_keys=True)
    _add_deviations(out)
    return out


def _add_deviations(out: xr.Dataset) -> None:
    from .dataset import set_var

    methods = list(out["method"].values)
    for v in COMMON:
        if v not in out:
            continue
        dims = out[v].dims[1:]
        val = {m: np.asarray(out[v].sel({"method": m}).values, float) for m in methods}
        se = {m: np.asarray(out[f"{v}_stderr"].sel({"method": m}).values, float) for m in methods}
        with np.errstate(invalid="ignore", divide="ignore"):
            if "grid" in methods and "dsmc" in methods:
                z = (val["grid"] - val["dsmc"]) / np.sqrt(se["grid"] ** 2 + se["dsmc"] ** 2)
                set_var(out, f"{v}_z", dims, z,
                        long_name=f"(grid - dsmc) / combined standard error of {v}", units="1")
            if "grid" in methods and "closure" in methods:
                p = 100.0 * (val["closure"] - val["grid"]) / val["grid"]
                set_var(out, f"{v}_closure_deviation", dims, p,
                        long_name=f"(closure - grid) / grid of {v}", units="percent")


def compare(scene, methods=None, preset: str | None = None, particles: int | None = None,
            time: float | None = None, seed: int | None = None, progress=None) -> xr.Dataset:
    """Run ``methods`` on ``scene`` and combine them (:func:`stack_methods`).

    methods: registered method names (None: the methods of the default compare set that treat
    the scene);
    preset: grid accuracy preset; particles, time (reduced units), seed: DSMC settings (None:
    the scene's ``[grid]``/``[dsmc]`` tables or the defaults); each method gets the options it
    accepts.  progress: callable(method) or None,
    called before each method starts.  A method that fails has status 2 and its message.
    """
    results = {}
    for m in (applicable(scene, compare_only=True) if methods is None else methods):
        if progress is not None:
            progress(m)
        results[m] = solve_or_fail(scene, m, preset=preset, seed=seed, particles=particles,
                                   time=time, progress=False)
    out = stack_methods(results)
    out.attrs["preset"] = preset or scene.grid.get("preset", "standard")
    return out


# ------------------------------------------------------------------------------ table
def _val(x, fmt="{:.6f}") -> str:
    x = float(x)
    return "nan" if not np.isfinite(x) else fmt.format(x)


def format_table(ds: xr.Dataset) -> str:
    """The compare table: T_i, T_1/T_2, a2_i, a3_i per method with uncertainties, the deviation
    grid - dsmc in combined standard errors, closure - grid in percent, and wall times."""
    methods = list(ds["method"].values)
    species = [str(s) for s in ds["species"].values]
    rows = []
    for v, label in (("temperature", "T"), ("temperature_ratio", "T_1/T_2"), ("a2", "a2"),
                     ("a3", "a3")):
        if v not in ds:
            continue
        if "species" in ds[v].dims:
            for k, sp in enumerate(species):
                rows.append((f"{label}[{sp}]", v, {"species": k}))
        else:
            rows.append((label, v, {}))
    w = 22
    head = f"{'quantity':<14}" + "".join(f"{m:>{w}}" for m in methods)
    has_z = any(f"{v}_z" in ds for v in COMMON)
    has_c = any(f"{v}_closure_deviation" in ds for v in COMMON)
    if has_z:
        head += f"{'(g-d)/se':>10}"
    if has_c:
        head += f"{'(c-g)/g':>10}"
    lines = [f"compare: scene {ds.attrs.get('scene_name', '?')}, d = {ds.attrs.get('dimension')}, "
             f"bath recipe {ds.attrs.get('bath_recipe')}; temperatures in units of T_b; "
             f"'±' one-sigma uncertainty (attrs stderr_source)", head, "-" * len(head)]
    for label, v, sel in rows:
        line = f"{label:<14}"
        for m in methods:
            x = ds[v].sel({"method": m}).isel(sel)
            s = ds[f"{v}_stderr"].sel({"method": m}).isel(sel) if f"{v}_stderr" in ds else np.nan
            cell = _val(x) if m == "closure" or not np.isfinite(float(s)) else \
                f"{_val(x)} ± {_val(s, '{:.1e}')}"
            line += f"{cell:>{w}}"
        if has_z:
            z = ds[f"{v}_z"].isel(sel) if f"{v}_z" in ds else np.nan
            line += f"{_val(z, '{:+.2f}'):>10}"
        if has_c:
            if v in ("a2", "a3"):
                line += f"{'-':>10}"
            else:
                p = ds[f"{v}_closure_deviation"].isel(sel)
                line += f"{_val(p, '{:+.3f}%'):>10}"
        lines.append(line)
    lines.append("-" * len(head))
    if "wall_time" in ds:
        lines.append(f"{'wall time [s]':<14}" + "".join(
            f"{_val(ds.wall_time.sel({'method': m}), '{:.3g}'):>{w}}" for m in methods))
    if "status" in ds:
        flags = {0: "ok", 1: "not converged", 2: "failed"}
        lines.append(f"{'status':<14}" + "".join(
            f"{flags.get(int(ds.status.sel({'method': m})), '?'):>{w}}" for m in methods))
    for m in methods:
        a = json.loads(ds.attrs.get(f"{m}_attrs", "{}"))
        if a.get("message") and "status" in ds and int(ds.status.sel({"method": m})) != 0:
            lines.append(f"  {m}: {a['message']}")
    if has_c:
        lines.append("  closure a2 = a3 = 0 by construction (Maxwellians): no percentage shown")
    return "\n".join(lines)
