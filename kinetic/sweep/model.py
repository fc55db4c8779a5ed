"""The sweep model and its file format: a base scene, axes over scene fields, one or more methods (``kinetic sweep``).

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
    continuation = true                # grid points start from a neighbour's solution
                                       # (kinetic.sweep.schedule; false: every point cold)
    max_points = 10000                 # size limit (default MAX_POINTS; --max-points)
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
across a code change keeps the finished points; each point file records its ``git_commit``),
nor is the continuation start (each point file records it in ``sweep_start``; continued and
cold results agree within their ``*_error``).  A failed task is recorded (status 2 and the
message) and the sweep goes on; ``--retry-failed`` recomputes failed tasks.
"""
from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SceneError
from ..methods import METHODS
from ..scene import Scene, builtin_dir, load_scene

__all__ = ["Axis", "Sweep", "sweep_from_dict", "load_sweep", "builtin_sweeps", "point_seed",
           "check_size", "SWEEP_KEYS", "AXIS_KEYS", "MAX_POINTS"]

SWEEP_KEYS = ("name", "description", "scene", "set", "methods", "preset", "seed", "mode", "axes",
              "dsmc", "continuation", "max_points")
#: largest sweep accepted without ``max_points`` (or ``--max-points``): every point is
#: validated and gets a task and a point file up front
MAX_POINTS = 10000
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
    continuation: bool = True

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
            start, stop, num = float(raw["start"]), float(raw["stop"]), raw["num"]
        except (KeyError, TypeError, ValueError):
            raise SceneError(f"{where}: need values = [...] or start, stop and num") from None
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise _err(f"{where}.num", num, "need a whole number of values, at least 1")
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
        if name in _RESERVED and path.startswith("species[") and "]" in path:
            idx = path[len("species["):path.index("]")]
            if idx in base.names:
                sp = idx
            elif idx.isdigit() and int(idx) < len(base.names):
                sp = base.names[int(idx)]
            else:
                raise SceneError(f"{where}.path = {path!r}: no species {idx!r}; the base scene "
                                 f"has {len(base.names)} (index 0 to {len(base.names) - 1} or "
                                 f"a name among {', '.join(base.names)})")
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
                    overrides: dict | None = None, max_points: int | None = None) -> Sweep:
    """Validate a TOML-shaped sweep mapping (raises SceneError with a one-line message);
    ``max_points`` overrides the file's size limit (:func:`check_size`)."""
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
    check_size(raw_axes, mode, len(methods), d.get("max_points") if max_points is None
               else max_points)
    axes = tuple(_axis(a, k, base) for k, a in enumerate(raw_axes))
    names = [a.name for a in axes]
    if len(set(names)) != len(names):
        raise _err("axes", names, "coordinate names must be distinct (give name = ...)")
    if mode == "list" and len({len(a.values) for a in axes}) != 1:
        raise _err("axes", [len(a.values) for a in axes], "mode = list needs equal lengths")
    preset = d.get("preset", base.grid.get("preset", "standard"))
    from ..grid.presets import PRESETS
    if preset not in PRESETS:
        raise _err("preset", preset, f"allowed are {', '.join(PRESETS)}")
    seed = d.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _err("seed", seed, "need a non-negative integer")
    dsmc = dict(d.get("dsmc", {}) or {})
    for k in dsmc:
        if k not in ("particles", "time"):
            raise SceneError(f"dsmc.{k}: unknown key; allowed keys: particles, time")
    cont = d.get("continuation", True)
    if not isinstance(cont, bool):
        raise _err("continuation", cont, "need true or false")
    sw = Sweep(name=str(d.get("name", name)), base=base, axes=axes, mode=mode,
               methods=tuple(methods), preset=preset, seed=seed, dsmc=dsmc,
               description=" ".join(str(d.get("description", "")).split()), continuation=cont)
    for i in range(sw.n_points):   # combinations must be valid too (e.g. list mode)
        sw.point_scene(i)
    return sw


def _raw_length(raw) -> int:
    """Number of values an axis table asks for (0 if it cannot tell; _axis then refuses)."""
    if not isinstance(raw, dict):
        return 0
    if isinstance(raw.get("values"), list):
        return len(raw["values"])
    num = raw.get("num")
    return num if isinstance(num, int) and not isinstance(num, bool) and num > 0 else 0


def check_size(raw_axes, mode: str, n_methods: int, max_points=None) -> None:
    """Refuse a sweep of more than ``max_points`` points (default :data:`MAX_POINTS`) from the
    axis tables alone, before any value is made or validated (SceneError saying the size and
    how to allow it)."""
    limit = MAX_POINTS if max_points is None else max_points
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
        raise _err("max_points", limit, "need a positive whole number")
    lengths = [_raw_length(a) for a in raw_axes]
    n = max(lengths, default=0) if mode == "list" else int(np.prod([float(k) for k in lengths]))
    if n > limit:
        raise SceneError(f"sweep size: {n:.3g} points x {n_methods} method(s) exceeds the limit "
                         f"of {limit} points (each point is validated and gets a task and a "
                         f"point file); set max_points = {n} in the sweep file or pass "
                         f"--max-points {n} to run it anyway")


def builtin_sweeps() -> dict:
    """Built-in sweep names (``kinetic/scenes/*sweep*.toml``) -> one-line descriptions."""
    out = {}
    for e in sorted(builtin_dir().iterdir(), key=lambda e: e.name):
        if e.name.endswith(".toml") and "sweep" in e.name:
            try:
                out[e.name[:-5]] = tomllib.loads(e.read_text("utf-8")).get("description", "")
            except tomllib.TOMLDecodeError:
                out[e.name[:-5]] = "(unreadable)"
    return out


def load_sweep(path_or_name, overrides: dict | None = None,
               max_points: int | None = None) -> Sweep:
    """Load a sweep from a TOML path or a built-in sweep name; ``overrides`` change the base
    scene (paths as in Scene.with_field); ``max_points``: the size limit (:func:`check_size`)."""
    p = Path(os.fspath(path_or_name))
    if p.is_file():
        try:
            d = tomllib.loads(p.read_text("utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SceneError(f"sweep file {p}: not valid TOML ({' '.join(str(exc).split())})") \
                from None
        return sweep_from_dict(d, name=p.stem, where=p.parent, overrides=overrides,
                               max_points=max_points)
    entry = builtin_dir().joinpath(f"{path_or_name}.toml")
    if "sweep" in str(path_or_name) and entry.is_file():
        return sweep_from_dict(tomllib.loads(entry.read_text("utf-8")), name=str(path_or_name),
                               overrides=overrides, max_points=max_points)
    raise SceneError(f"sweep = {str(path_or_name)!r}: no such file or built-in sweep; built-ins: "
                     f"{', '.join(builtin_sweeps())}")
