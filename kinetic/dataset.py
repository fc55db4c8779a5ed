"""One output schema for every method (closure, grid, DSMC): xarray Datasets and netCDF I/O.

Conventions (the dataset schema of kinetic.dataset): dimension ``species`` with the species names as coordinate;
temperatures in units of the bath temperature ``T_b`` (units "1", attribute
``reference = "bath temperature T_b"``); velocities/speeds reduced by each species' thermal speed;
scalar ``status`` (int8 with CF ``flag_values``/``flag_meanings``) and global attribute
``message``; ``attrs["method"]`` is "closure", "grid" or "dsmc".  Attributes hold only
str/int/float/arrays (no bool/None/dict; JSON for structures), so that netCDF accepts them.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import functools
import json
import os
import subprocess
import sys
import tempfile
import threading
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = [
    "VARIABLES", "SPEED_EDGES", "COMPONENT_EDGES", "TAIL_C", "STATUS_OK", "STATUS_NOT_CONVERGED",
    "STATUS_FAILED", "new_dataset", "set_var", "set_status", "add_reduced_speed_coords",
    "write_dataset", "open_dataset", "provenance", "remove_stale_temporaries", "deferred_vars",
]

SPEED_EDGES = np.linspace(0.0, 6.0, 61)
COMPONENT_EDGES = np.linspace(-8.0, 8.0, 161)
TAIL_C = np.array([1, 2, 3, 4, 5, 6, 8, 10, 12], dtype=np.float64)
STATUS_OK, STATUS_NOT_CONVERGED, STATUS_FAILED = 0, 1, 2
_TB = "bath temperature T_b"

# name -> CF-style attributes.  "1" means dimensionless in reduced units (reference named).
VARIABLES: dict[str, dict] = {
    "f": {"long_name": "velocity distribution f_i(c), normalised to unit integral over reduced "
                       "velocity", "units": "1"},
    "c": {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i)", "units": "1"},
    "speed": {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i)", "units": "1"},
    "c_bin": {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i) (bin centre)", "units": "1"},
    "w_bin": {"long_name": "velocity component v_x / sqrt(T_i / m_i) (bin centre)", "units": "1"},
    "c_tail": {"long_name": "reduced speed |v| / sqrt(2 T_i / m_i) for tail diagnostics",
               "units": "1"},
    "t": {"long_name": "time", "units": "1", "reference": "reduced time unit (docs/physics.md#units)"},
    "temperature": {"long_name": "partial temperature T_i", "units": "1", "reference": _TB},
    "temperature_t": {"long_name": "partial temperature T_i(t)", "units": "1", "reference": _TB},
    "temperature_ratio": {"long_name": "temperature ratio T_1 / T_2", "units": "1"},
    "temperature_axis_t": {"long_name": "partial temperature per axis T_i,k (t)", "units": "1",
                           "reference": _TB},
    "drift_velocity_t": {"long_name": "drift velocity u_i,k (t)", "units": "1",
                         "reference": "sqrt(T_b / reference mass)"},
    "a2": {"long_name": "Sonine coefficient a2 = <c^4>/<c^4>_M - 1", "units": "1"},
    "a3": {"long_name": "Sonine coefficient a3 = -<c^6>/<c^6>_M + 3<c^4>/<c^4>_M - 2",
           "units": "1"},
    "cooling_rate": {"long_name": "collisional cooling rate zeta_i", "units": "1",
                     "reference": "inverse reduced time unit"},
    "tail_exponent": {"long_name": "local tail exponent b(c) = d ln phi / d ln c",
                      "units": "1"},
    "phi": {"long_name": "tail function phi(c) = -ln(f(c)/f(0))", "units": "1"},
    "overpopulation": {"long_name": "overpopulation R(c) = f(c) / f_M(c) at T_i", "units": "1"},
    "tail_speed": {"long_name": "reduced speed where f/f(0) = 1e-12", "units": "1"},
    "speed_pdf": {"long_name": "pdf of the reduced speed c", "units": "1"},
    "speed_counts": {"long_name": "histogram counts of the reduced speed c", "units": "1"},
    "component_pdf": {"long_name": "pdf of one velocity component / sqrt(T_i/m_i)", "units": "1"},
    "component_counts": {"long_name": "histogram counts of one velocity component / sqrt(T_i/m_i)",
                         "units": "1"},
    "mass_residual": {"long_name": "relative mass-conservation residual", "units": "1"},
    "energy_residual": {"long_name": "relative steady-state energy-balance residual "
                                     "(docs/physics.md#exact-identities, v^2 moment; relative to the larger of bath "
                                     "injection and collisional turnover)", "units": "1"},
    "fourth_moment_residual": {"long_name": "relative steady-state v^4-moment residual "
                                            "(docs/physics.md#exact-identities)", "units": "1"},
    "status": {"long_name": "solver status", "units": "1"},
    "wall_time": {"long_name": "wall-clock time of the computation", "units": "s"},
    "iterations": {"long_name": "solver iterations", "units": "1"},
    "mass": {"long_name": "species mass m_i", "units": "1", "reference": "reference mass"},
    "diameter": {"long_name": "species diameter s_i", "units": "1",
                 "reference": "reference diameter"},
    "density": {"long_name": "number density n_i", "units": "1",
                "reference": "reference diameter^-d"},
    "concentration": {"long_name": "concentration x_i = n_i / n", "units": "1"},
}
_STATUS_FLAGS = {"flag_values": np.array([0, 1, 2], dtype=np.int8),
                 "flag_meanings": "ok not_converged failed"}


def _var_attrs(name: str) -> dict:
    """CF attributes for a variable, generic for ``<name>_stderr`` and ``<name>_error``."""
    if name in VARIABLES:
        return dict(VARIABLES[name])
    for suffix, what in (("_stderr", "standard error of"), ("_error", "error estimate of")):
        if name.endswith(suffix) and name[: -len(suffix)] in VARIABLES:
            base = VARIABLES[name[: -len(suffix)]]
            out = dict(base)
            out["long_name"] = f"{what} {base['long_name']}"
            return out
    return {}


@functools.lru_cache(maxsize=1)
@functools.lru_cache(maxsize=1)
def _git_commit() -> str:
    """The source tree's commit (``-dirty`` with uncommitted changes), read once per process."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        if sha.returncode != 0:
            return ""
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                "."], cwd=here, capture_output=True, text=True, timeout=5)
        return sha.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return ""


def _threads() -> int:
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS"):
        v = os.environ.get(var, "")
        if v.isdigit():
            return int(v)
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - non-Linux
        return os.cpu_count() or 1


def _version() -> str:
    from . import __version__
    return __version__


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


@functools.lru_cache(maxsize=1)
def _library_versions() -> str:
    """JSON of the installed versions of the libraries a result depends on (once per process:
    a sweep writes hundreds of datasets)."""
    libs = {}
    for lib in ("numpy", "scipy", "xarray", "netCDF4", "numba"):
        try:
            libs[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            pass
    return json.dumps(libs, sort_keys=True)


def provenance() -> dict:
    """Provenance attributes: package version, git commit, library versions, threads, time."""
    from . import __version__

    out = {"kinetic_version": __version__, "library_versions": _library_versions(),
           "threads": _threads(),
           "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    commit = _git_commit()
    if commit:
        out["git_commit"] = commit
    return out


def new_dataset(scene, method: str) -> xr.Dataset:
    """Empty dataset with the species coordinate, scene parameters and provenance attributes."""
    ds = xr.Dataset(coords={"species": ("species", list(scene.names))})
    ds["species"].attrs["long_name"] = "species name"
    ds["species"].attrs["units"] = "1"
    with deferred_vars(ds):
        for name, values in (("mass", scene.masses), ("diameter", scene.diameters),
                             ("density", scene.densities), ("concentration", scene.concentrations)):
            set_var(ds, name, ("species",), values)
    ds.attrs.update({"Conventions": "CF-1.8", "title": f"{method} result for scene {scene.name}",
                     "source": f"kinetic {_version()} ({method})",
                     "history": f"{_now()} created by kinetic ({method})",
                     "method": method, "scene": scene.to_json(),
                     "scene_name": scene.name, "dimension": int(scene.dimension),
                     "bath_recipe": scene.bath.recipe, "message": ""})
    ds.attrs.update(provenance())
    return ds


def set_var(ds: xr.Dataset, name: str, dims, data, **attrs) -> None:
    """Set variable ``name`` with CF attributes from :data:`VARIABLES` (overridden by ``attrs``)."""
    if isinstance(dims, str):
        dims = (dims,)
    full = _var_attrs(name)
    full.update(attrs)
    full.setdefault("long_name", name.replace("_", " "))
    full.setdefault("units", "1")
    if name == "status":
        data = np.asarray(data, dtype=np.int8)
        full.update(_STATUS_FLAGS)
    var = xr.Variable(tuple(dims), np.asarray(data), _clean_attrs(full))
    pending = _DEFERRED.get(id(ds))
    if pending is not None:
        pending[name] = var
    else:
        ds[name] = var


#: id(dataset) -> {name: Variable} collected by set_var inside :func:`deferred_vars`
_DEFERRED: dict = {}


@contextlib.contextmanager
def deferred_vars(ds: xr.Dataset):
    """Inside the block, :func:`set_var` on ``ds`` collects its variables, and they are added
    in one update when the block ends (each assignment to a dataset merges and aligns it
    anew: 0.6 ms a variable, 1.1 ms for 40 in one update, measured).  Variables set inside
    the block cannot be read before it ends; if it raises, they are not added."""
    key = id(ds)
    if key in _DEFERRED:
        yield ds
        return
    pending = _DEFERRED[key] = {}
    try:
        yield ds
    finally:
        del _DEFERRED[key]
    ds.update(pending)


def set_status(ds: xr.Dataset, status: int, message: str = "") -> None:
    """Set the scalar ``status`` variable and the global ``message`` attribute."""
    set_var(ds, "status", (), status)
    ds.attrs["message"] = " ".join(str(message).split())


def add_reduced_speed_coords(ds: xr.Dataset) -> None:
    """Add the histogram coordinates ``c_bin``, ``w_bin`` (bin centres, with CF bounds) and
    ``c_tail``; the edges are also stored as attributes ``edges``."""
    for dim, edges in (("c_bin", SPEED_EDGES), ("w_bin", COMPONENT_EDGES)):
        centres = 0.5 * (edges[1:] + edges[:-1])
        ds.coords[dim] = (dim, centres)
        ds[dim].attrs = dict(_var_attrs(dim), edges=edges, bounds=f"{dim}_bounds")
        ds.coords[f"{dim}_bounds"] = ((dim, "nv"), np.stack([edges[:-1], edges[1:]], axis=1))
        ds[f"{dim}_bounds"].attrs = {"long_name": f"edges of {dim}", "units": "1"}
    ds.coords["c_tail"] = ("c_tail", TAIL_C)
    ds["c_tail"].attrs = _var_attrs("c_tail")


def _clean_attrs(attrs: dict) -> dict:
    out = {}
    for k, v in attrs.items():
        if v is None:
            continue
        if isinstance(v, (bool, np.bool_)):
            v = int(v)
        elif isinstance(v, (dict, list, tuple)) and not (
                isinstance(v, (list, tuple)) and all(isinstance(x, (int, float)) and
                                                     not isinstance(x, bool) for x in v)):
            v = json.dumps(v, default=str, sort_keys=True)
        elif isinstance(v, Path):
            v = str(v)
        out[k] = v
    return out


# The HDF5 library under netCDF4 is not thread-safe: writers and readers in threads of one
# process (a Dask LocalCluster with thread workers) crashed it with a segmentation fault.
_NETCDF_LOCK = threading.RLock()


def _netcdf_ready(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.copy(deep=False)
    ds.attrs = _clean_attrs(ds.attrs)
    for name in ds.variables:
        ds[name].attrs = _clean_attrs(ds[name].attrs)
        if ds[name].dtype == bool:
            ds[name] = ds[name].astype(np.int8)
    return ds


def remove_stale_temporaries(folder: Path, name: str = "") -> int:
    """Delete ``<name>.tmp<pid>-*`` files in ``folder`` (every ``*.tmp*`` file when ``name`` is
    empty) whose writer process is gone: a writer killed mid-write.  Returns how many."""
    n = 0
    for tmp in Path(folder).glob(f"{name}*.tmp*" if not name else f"{name}.tmp*"):
        pid = tmp.name.rsplit(".tmp", 1)[-1].split("-", 1)[0]
        alive = False      # the older naming without a pid: its writer ended long ago
        if pid.isdigit():
            try:
                os.kill(int(pid), 0)
                alive = True
            except ProcessLookupError:
                alive = False
            except PermissionError:
                alive = True
        if not alive:
            try:
                tmp.unlink()
                n += 1
            except OSError:
                pass
    return n


@contextlib.contextmanager
def _no_distributed_import():
    """While writing: ``import distributed`` fails if dask.distributed is installed but not
    yet imported.  xarray's netCDF writer asks an installed dask for its scheduler, and dask
    imports distributed to look for a client (0.13 s CPU of a 0.14 s first write, measured);
    these datasets hold numpy arrays and no client exists.  A process that already imported
    distributed (the dask engine) is left alone."""
    if "distributed" in sys.modules:
        yield
        return
    sys.modules["distributed"] = None     # the import system's "not importable" marker
    try:
        yield
    finally:
        if sys.modules.get("distributed", 0) is None:
            del sys.modules["distributed"]


def write_dataset(ds: xr.Dataset, path) -> None:
    """Write ``ds`` to netCDF atomically: a temporary file in the same folder (fsynced), then
    ``os.replace``.  An interrupted write leaves any previous file at ``path`` intact."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(folder, path.name)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f"{path.name}.tmp{os.getpid()}-")
    os.close(fd)
    try:
        with _NETCDF_LOCK, _no_distributed_import():
            _netcdf_ready(ds).to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename durable
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def open_dataset(path) -> xr.Dataset:
    """Open a kinetic netCDF file fully into memory (the file is closed again)."""
    with _NETCDF_LOCK, xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()
