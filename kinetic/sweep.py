"""Parameter sweeps: a base scene, axes over scene fields, one or more methods (``kinetic sweep``).

Sweep file (TOML)::

    name = "my_sweep"                  # optional (default: file name)
    description = "one line"
    scene = "paper_fig2"               # built-in name or path (relative to this file), or an
                                       # inline [scene] table with the scene's own tables
    set = { "bath.rate" = 0.1 }        # optional fixed changes of the base scene
    methods = ["closure", "grid"]      # any of closure, grid, dsmc (default ["closure"])
    preset = "draft"                   # grid preset (default: the scene's [grid] preset, standard)
    seed = 2024                        # sweep seed: per-point DSMC seeds derive from it
    mode = "product"                   # "product" (Cartesian, default) or "list" (zip the axes)
    # [dsmc] particles = ..., time = ...   optional DSMC settings for every point

    [[axes]]
    path = "mass_ratio"                # any path of Scene.with_field
    values = [0.1, 0.2, 0.5]
    [[axes]]
    path = "collisions.restitution"
    name = "restitution"               # coordinate name (default: last path component)
    start = 0.05                       # or values = [...]; linspace start/stop/num
    stop = 1.0                         # (log = true for geometric spacing)
    num = 20

Output: one dataset whose sweep axes are coordinates (product mode: one dimension per axis;
list mode: a ``point`` dimension with the axes as coordinates along it), plus a ``method``
dimension when more than one method is run (select with ``ds.sel({"method": "grid"})`` --
``.sel(method=...)`` is xarray's own keyword).  Variables are those of the methods whose dims are
among species/c_bin/w_bin/c_tail, uncertainties harmonised as in :mod:`kinetic.compare`, plus
``status`` and ``message`` per point and method, ``point_seed`` and the species' scene parameters.

Crash safety: every (point, method) task writes its own netCDF file atomically into the work
folder ``<output>.parts/`` as soon as it finishes; the file name carries a hash of the task
(scene, method, preset, seed, DSMC settings, package version), so a rerun skips exactly the
finished tasks and recomputes changed ones.  The git commit is not part of the hash (a resume
across a code change keeps the finished points; each point file records its ``git_commit``).  A failed task is recorded (status 2 and the message) and the sweep goes
on; ``--retry-failed`` recomputes failed tasks.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from .engines import METHODS, make_engine, run_task
from .scene import Scene, SceneError, load_scene

__all__ = ["Axis", "Sweep", "load_sweep", "builtin_sweeps", "run_sweep", "assemble",
           "point_seed", "cli_sweep", "add_arguments"]

SWEEP_KEYS = ("name", "description", "scene", "set", "methods", "preset", "seed", "mode", "axes",
              "dsmc")
AXIS_KEYS = ("path", "name", "values", "start", "stop", "num", "log", "long_name", "units")

# coordinate attributes for well-known paths
_AXIS_ATTRS = {
    "collisions.restitution": ("common restitution coefficient alpha", "1"),
    "alpha": ("common restitution coefficient alpha", "1"),
    "restitution": ("common restitution coefficient alpha", "1"),
    "mass_ratio": ("mass ratio m_1 / m_2 (m_1 fixed)", "1"),
    "diameter_ratio": ("diameter ratio s_1 / s_2 (s_1 fixed)", "1"),
    "bath.rate": ("bath rate (gamma for recipe 1, beta for recipe 2)", "1"),
    "tau_b": ("bath relaxation time tau_b = 1 / beta", "1"),
    "system.collision_time": ("mean free time tau_c at T_b", "1"),
    "collision_time": ("mean free time tau_c at T_b", "1"),
    "bath.temperature": ("bath temperature T_b", "1"),
}
_RESERVED = {"mass", "diameter", "density", "concentration", "species", "method", "point",
             "status", "message", "temperature", "c_bin", "w_bin", "c_tail", "nv"}


@dataclass(frozen=True)
class Axis:
    """One sweep axis: scene field ``path`` (Scene.with_field), coordinate ``name``, values."""

    path: str
    name: str
    values: tuple
    long_name: str = ""
    units: str = "1"


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: base scene, axes, mode, methods, grid preset, seed, DSMC settings."""

    name: str
    base: Scene
    axes: tuple
    mode: str = "product"
    methods: tuple = ("closure",)
    preset: str = "standard"
    seed: int = 0
    dsmc: dict = field(default_factory=dict)
    description: str = ""

    @property
    def shape(self) -> tuple:
        if self.mode == "list":
            return (len(self.axes[0].values),)
        return tuple(len(a.values) for a in self.axes)

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape))

    def point_values(self, index: int) -> dict:
        """Axis name -> value of point ``index`` (C order over the axes in product mode)."""
        if self.mode == "list":
            return {a.name: a.values[index] for a in self.axes}
        idx = np.unravel_index(index, self.shape)
        return {a.name: a.values[i] for a, i in zip(self.axes, idx)}

    def point_scene(self, index: int) -> Scene:
        """The scene of point ``index`` (raises SceneError if the values are invalid)."""
        vals = self.point_values(index)
        changes = {a.path: vals[a.name] for a in self.axes}
        return self.base.with_fields(changes)


def point_seed(sweep_seed: int, index: int) -> int:
    """Seed of point ``index``: ``SeedSequence(sweep_seed, spawn_key=(index,))``, i.e. the
    index-th child of ``SeedSequence(sweep_seed).spawn(...)``; independent of scheduling."""
    ss = np.random.SeedSequence(int(sweep_seed), spawn_key=(int(index),))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def _err(what, value, allowed) -> SceneError:
    return SceneError(f"{what} = {value!r}: {allowed}")


def _axis(raw, k: int, base: Scene) -> Axis:
    where = f"axes[{k}]"
    if not isinstance(raw, dict):
        raise _err(where, raw, "must be a table with path and values (or start, stop, num)")
    for key in raw:
        if key not in AXIS_KEYS:
            raise SceneError(f"{where}.{key}: unknown key; allowed keys: {', '.join(AXIS_KEYS)}")
    path = raw.get("path")
    if not isinstance(path, str) or not path:
        raise _err(f"{where}.path", path, "need a scene field path, e.g. collisions.restitution")
    if "values" in raw:
        if any(k in raw for k in ("start", "stop", "num")):
            raise SceneError(f"{where}: give values or start/stop/num, not both")
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(f"{where}.values", vals, "need a non-empty array")
    else:
        try:
            start, stop, num = float(raw["start"]), float(raw["stop"]), int(raw["num"])
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"{where}: need values = [...] or start, stop and num") from None
        if num < 1:
            raise _err(f"{where}.num", num, "need at least 1")
        if raw.get("log", False):
            if start <= 0 or stop <= 0:
                raise SceneError(f"{where}: log = true needs start, stop > 0")
            arr = np.geomspace(start, stop, num)
        else:
            arr = np.linspace(start, stop, num)
        vals = [float(f"{v:.12g}") for v in arr]   # 0.1 + 0.05 k prints and selects exactly
    if len(set(map(repr, vals))) != len(vals):
        raise _err(f"{where}.values", vals, "values must be distinct")
    name = raw.get("name")
    if name is None:
        name = path.split(".")[-1].split("]")[-1] or path
        if name in _RESERVED and path.startswith("species["):
            idx = path[len("species["):path.index("]")]
            sp = idx if idx in base.names else base.names[int(idx)]
            name = f"{name}_{sp}"
        elif name in _RESERVED:
            name = path.replace(".", "_")
    if not isinstance(name, str) or not name.isidentifier() or name in _RESERVED:
        raise _err(f"{where}.name", name, "need an identifier that is not a variable name ("
                   + ", ".join(sorted(_RESERVED)) + ")")
    try:  # every value must give a valid scene on its own
        for v in vals:
            base.with_field(path, v)
    except SceneError as exc:
        raise SceneError(f"{where} ({path}): {exc}") from None
    ln, un = _AXIS_ATTRS.get(path, (f"scene field {path}", "1"))
    return Axis(path=path, name=name, values=tuple(vals), long_name=raw.get("long_name", ln),
                units=raw.get("units", un))


def sweep_from_dict(d: dict, name: str = "sweep", where: Path | None = None,
                    overrides: dict | None = None) -> Sweep:
    """Validate a TOML-shaped sweep mapping (raises SceneError with a one-line message)."""
    for key in d:
        if key not in SWEEP_KEYS:
            raise SceneError(f"{key}: unknown sweep key; allowed keys: {', '.join(SWEEP_KEYS)}")
    sc = d.get("scene")
    if isinstance(sc, dict):
        base = Scene.from_dict(sc, name=d.get("name", name))
    elif isinstance(sc, str):
        p = Path(sc)
        if where is not None and not p.is_absolute() and (where / p).is_file():
            p = where / p
        base = load_scene(p if p.is_file() else sc)
    else:
        raise _err("scene", sc, "need a built-in scene name, a path or an inline [scene] table")
    changes = dict(d.get("set", {}) or {})
    changes.update(overrides or {})
    if changes:
        base = base.with_fields(changes)
    methods = d.get("methods", ["closure"])
    if isinstance(methods, str):
        methods = [methods]
    if not methods or any(m not in METHODS for m in methods) or len(set(methods)) != len(methods):
        raise _err("methods", methods, f"need distinct methods among {', '.join(METHODS)}")
    mode = d.get("mode", "product")
    if mode not in ("product", "list"):
        raise _err("mode", mode, "allowed values: product, list")
    raw_axes = d.get("axes")
    if not isinstance(raw_axes, list) or not raw_axes:
        raise _err("axes", raw_axes, "need at least one [[axes]] table")
    axes = tuple(_axis(a, k, base) for k, a in enumerate(raw_axes))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise _err("axes", names, "coordinate names must be distinct (give name = ...)")
    if mode == "list" and len({len(a.values) for a in axes}) != 1:
        raise _err("axes", [len(a.values) for a in axes], "mode = list needs equal lengths")
    preset = d.get("preset", base.grid.get("preset", "standard"))
    from .solver import PRESETS
    if preset not in PRESETS:
        raise _err("preset", preset, f"allowed are {', '.join(PRESETS)}")
    seed = d.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _err("seed", seed, "need a non-negative integer")
    dsmc = dict(d.get("dsmc", {}) or {})
    for k in dsmc:
        if k not in ("particles", "time"):
            raise SceneError(f"dsmc.{k}: unknown key; allowed keys: particles, time")
    sw = Sweep(name=str(d.get("name", name)), base=base, axes=axes, mode=mode,
               methods=tuple(methods), preset=preset, seed=seed, dsmc=dsmc,
               description=" ".join(str(d.get("description", "")).split()))
    for i in range(sw.n_points):   # combinations must be valid too (e.g. list mode)
        sw.point_scene(i)
    return sw


def _builtin_dir():
    from importlib import resources
    return resources.files("kinetic").joinpath("scenes")


def builtin_sweeps() -> dict:
    """Built-in sweep names (``kinetic/scenes/*sweep*.toml``) -> one-line descriptions."""
    out = {}
    for e in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if e.name.endswith(".toml") and "sweep" in e.name:
            try:
                out[e.name[:-5]] = tomllib.loads(e.read_text("utf-8")).get("description", "")
            except tomllib.TOMLDecodeError:
                out[e.name[:-5]] = "(unreadable)"
    return out


def load_sweep(path_or_name, overrides: dict | None = None) -> Sweep:
    """Load a sweep from a TOML path or a built-in sweep name; ``overrides`` change the base
    scene (paths as in Scene.with_field)."""
    p = Path(os.fspath(path_or_name))
    if p.is_file():
        try:
            d = tomllib.loads(p.read_text("utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SceneError(f"sweep file {p}: not valid TOML ({' '.join(str(exc).split())})") \
                from None
        return sweep_from_dict(d, name=p.stem, where=p.parent, overrides=overrides)
    entry = _builtin_dir().joinpath(f"{path_or_name}.toml")
    if "sweep" in str(path_or_name) and entry.is_file():
        return sweep_from_dict(tomllib.loads(entry.read_text("utf-8")), name=str(path_or_name),
                               overrides=overrides)
    raise SceneError(f"sweep = {str(path_or_name)!r}: no such file or built-in sweep; built-ins: "
                     f"{', '.join(builtin_sweeps())}")


# ------------------------------------------------------------------------------- tasks
def _task_key(scene_json, method, preset, seed, dsmc) -> str:
    from . import __version__
    spec = {"scene": json.loads(scene_json), "method": method, "version": __version__}
    if method == "grid":
        spec["preset"] = preset
    if method == "dsmc":
        spec.update(seed=seed, dsmc=dsmc)
    text = json.dumps(spec, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def work_folder(output) -> Path:
    """The work folder of a sweep writing ``output``: ``<output>.parts`` next to it."""
    output = Path(output)
    return output.with_name(output.name + ".parts")


def make_tasks(sw: Sweep, folder: Path) -> list:
    """One task dict per (point, method), with its point file path in ``folder``."""
    tasks = []
    for i in range(sw.n_points):
        scene = sw.point_scene(i)
        sj = scene.to_json()
        seed = point_seed(sw.seed, i)
        for m in sw.methods:
            key = _task_key(sj, m, sw.preset, seed, sw.dsmc)
            tasks.append({
                "index": i, "method": m, "scene": sj, "name": scene.name,
                "preset": sw.preset, "seed": seed, "particles": sw.dsmc.get("particles"),
                "time": sw.dsmc.get("time"),
                "path": str(folder / f"p{i:05d}-{m}-{key}.nc"),
                "attrs": {"sweep_name": sw.name, "sweep_point": i, "sweep_task_key": key,
                          "point_seed": seed,
                          "sweep_point_values": json.dumps(sw.point_values(i))},
            })
    return tasks


def _finished(path: str, retry_failed: bool) -> bool:
    if not os.path.isfile(path):
        return False
    if not retry_failed:
        return True
    try:
        from .dataset import open_dataset
        return int(open_dataset(path)["status"].values) != 2
    except Exception:  # noqa: BLE001 - unreadable: recompute
        return False


class _Progress:
    """Progress bar over tasks on stderr (only when stderr is a terminal)."""

    def __init__(self, total: int, enabled: bool, stream=sys.stderr):
        self.total, self.enabled, self.stream = total, enabled, stream
        self.n = self.failed = 0
        self.t0 = time.perf_counter()

    def update(self, failed: bool) -> None:
        self.n += 1
        self.failed += bool(failed)
        if not self.enabled:
            return
        frac = self.n / max(1, self.total)
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        el = time.perf_counter() - self.t0
        eta = el / frac - el if frac > 0 else float("nan")
        self.stream.write(f"\r  [{bar}] {self.n}/{self.total} tasks, {self.failed} failed, "
                          f"{el:.0f} s elapsed, ~{eta:.0f} s left ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.n:
            self.stream.write("\n")
            self.stream.flush()


@dataclass
class SweepSummary:
    """Counts of a sweep run: computed (done), skipped (finished before), failed, wall time (s)."""

    total: int
    done: int
    skipped: int
    failed: int
    lost: int
    wall_time: float
    engine: str
    output: str = ""

    def __str__(self) -> str:
        s = (f"sweep: {self.total} tasks: {self.done} done, {self.skipped} skipped (finished "
             f"before), {self.failed} failed")
        if self.lost:
            s += f" ({self.lost} lost to a worker error; rerun to retry them)"
        s += f"; wall time {self.wall_time:.1f} s; engine {self.engine}"
        if self.output:
            s += f"; wrote {self.output}"
        return s


def run_sweep(sw: Sweep, output, engine=None, progress: bool | None = None,
              retry_failed: bool = False, log=None):
    """Run (or resume) sweep ``sw``; write the assembled dataset to ``output``.

    engine: an engine from :mod:`kinetic.engines` (default: process pool on all cores).
    Returns (dataset, SweepSummary).  Finished tasks in the work folder are skipped.
    """
    t0 = time.perf_counter()
    output = Path(output)
    folder = work_folder(output)
    folder.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(sw, folder)
    todo = [t for t in tasks if not _finished(t["path"], retry_failed)]
    skipped = len(tasks) - len(todo)
    own_engine = engine is None
    if engine is None:
        engine = make_engine("pool")
    bar = _Progress(len(todo), sys.stderr.isatty() if progress is None else progress)
    done = failed = lost = 0
    try:
        for task, res, err in engine.run(run_task, todo):
            if err is not None:
                lost += 1
                failed += 1
                if log:
                    log(f"task {task['index']} ({task['method']}) lost: {err}")
            else:
                done += 1
                failed += res["status"] == 2
            bar.update(err is not None or res["status"] == 2)
    finally:
        bar.close()
        if own_engine:
            engine.close()
    ds = assemble(sw, tasks)
    from .dataset import write_dataset
    write_dataset(ds, output)
    summ = SweepSummary(total=len(tasks), done=done, skipped=skipped, failed=failed, lost=lost,
                        wall_time=time.perf_counter() - t0, engine=engine.describe(),
                        output=str(output))
    return ds, summ


# ------------------------------------------------------------------------------ assembly
def assemble(sw: Sweep, tasks: list) -> xr.Dataset:
    """Read the point files of ``tasks`` into one dataset with the sweep axes as coordinates
    (missing files count as failed with message "not computed")."""
    from .compare import COMMON, STACK_DIMS, uncertainty
    from .dataset import STATUS_FAILED, open_dataset, set_var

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
    from .compare import STDERR_SOURCE
    from .dataset import provenance
    out.attrs.update({"Conventions": "CF-1.8", "method": "sweep", "methods": ",".join(methods),
                      "sweep_name": sw.name, "sweep_description": sw.description,
                      "sweep_mode": sw.mode, "sweep_seed": int(sw.seed), "preset": sw.preset,
                      "sweep_axes": json.dumps([{"name": a.name, "path": a.path,
                                                 "values": list(a.values)} for a in sw.axes]),
                      "scene": sw.base.to_json(), "scene_name": sw.base.name,
                      "dimension": int(sw.base.dimension), "bath_recipe": sw.base.bath.recipe,
                      "stderr_source": json.dumps({m: STDERR_SOURCE[m] for m in methods}),
                      "dsmc_settings": json.dumps(sw.dsmc),
                      "message": f"{int((status == 2).sum())} of {status.size} tasks failed"})
    out.attrs.update(provenance())
    return out


# ----------------------------------------------------------------------------------- CLI
def add_arguments(p) -> None:
    """Options of ``kinetic sweep`` (the sweep file and -o come from kinetic.cli)."""
    p.add_argument("--engine", choices=("pool", "serial", "dask"), default="pool",
                   help="where tasks run (default: local process pool, spawn context)")
    p.add_argument("--workers", "-j", type=int, default=None,
                   help="worker processes (default: all cores)")
    p.add_argument("--threads", type=int, default=None,
                   help="numba threads per task (default: cores // workers)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask.distributed scheduler, e.g. tcp://host:8786 (implies --engine dask)")
    p.add_argument("--dask-local", type=int, default=None, metavar="N",
                   help="start a dask LocalCluster with N workers (implies --engine dask)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="change the base scene, e.g. --set bath.rate=0.2 (repeatable)")
    p.add_argument("--retry-failed", action="store_true", help="recompute failed tasks")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--list", action="store_true", help="list the built-in sweeps and exit")


def cli_sweep(args) -> int:
    """``kinetic sweep SWEEP.toml [-o OUT.nc]``: run or resume a sweep, print the summary."""
    from .cli import UserError, _parse_value

    if getattr(args, "list", False):
        for k, v in builtin_sweeps().items():
            print(f"{k}  {' '.join(str(v).split())}")
        return 0
    over = {}
    for item in args.overrides or []:
        if "=" not in item:
            raise UserError(f"--set {item!r}: expected PATH=VALUE")
        k, v = item.split("=", 1)
        over[k.strip()] = _parse_value(v.strip())
    sw = load_sweep(args.sweep, over)
    for opt in ("workers", "threads", "dask_local"):
        v = getattr(args, opt)
        if v is not None and v < 1:
            raise UserError(f"--{opt.replace('_', '-')} = {v}: need at least 1")
    output = args.output or f"{sw.name}.nc"
    if Path(output).is_dir():
        output = str(Path(output) / f"{sw.name}.nc")
    try:
        engine = make_engine(args.engine, workers=args.workers, threads=args.threads,
                             scheduler=args.scheduler, dask_local=args.dask_local)
    except (OSError, RuntimeError, ValueError) as exc:
        raise UserError(f"engine: {' '.join(str(exc).split())}") from None
    print(f"sweep {sw.name}: {sw.n_points} points x {len(sw.methods)} method(s) "
          f"({', '.join(sw.methods)}), axes "
          + ", ".join(f"{a.name}[{len(a.values)}]" for a in sw.axes)
          + f"; work folder {work_folder(output)}; engine {engine.describe()}", file=sys.stderr)
    try:
        _, summ = run_sweep(sw, output, engine=engine,
                            progress=False if args.no_progress else None,
                            retry_failed=args.retry_failed,
                            log=lambda s: print(f"  {s}", file=sys.stderr))
    finally:
        engine.close()
    print(summ)
    return 0 if summ.failed == 0 else 1
