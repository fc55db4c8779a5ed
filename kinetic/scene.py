"""Scenes: the validated, frozen description of a homogeneous granular mixture.

A scene is a TOML file (format in README.md) or the equivalent :class:`Scene` object.
Physics and notation: ``shared/PHYSICS.md`` (sections 1, 4 and 7).

Units are reduced: bath temperature ``T_b``, a reference mass and a reference diameter set the
scale; time follows from them (PHYSICS.md section 7).  Densities are number densities ``n_i``
(particles per unit area in 2-D, per unit volume in 3-D).  When ``[system] collision_time`` is
given, the densities are rescaled (keeping the concentrations ``x_i = n_i/n``) so that the mean
free time at ``T_b``,

    1/tau_c = sum_i x_i sum_j n_j sigma_ij^(d-1) B_1 <|g_ij|>,
    <|g_ij|> = sqrt(2 T_b (1/m_i + 1/m_j)) Gamma((d+1)/2) / Gamma(d/2),

equals that value.  Every validation failure raises :class:`SceneError` with a one-line message
that names the field, the offending value and the allowed range.
"""
from __future__ import annotations

import copy
import json
import math
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "SceneError", "Species", "Bath", "Scene", "FrozenMap", "load_scene", "builtin_scenes",
    "DEFAULT_SCENE", "angular_b", "RECIPES",
]

DEFAULT_SCENE = "paper_default"
RECIPES = ("1", "2", "white_noise", "none")


class SceneError(ValueError):
    """Invalid scene input. The message is one line naming field, value and allowed range."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


def angular_b(k: int | float, d: int) -> float:
    """Angular integral ``B_k = int ds Theta(s.g)(s.g)^k = pi^((d-1)/2) G((k+1)/2) / G((k+d)/2)``.

    PHYSICS.md section 3 (B_1 = 2 in 2-D, pi in 3-D; B_3 = 4/3 in 2-D, pi/2 in 3-D).
    """
    return math.pi ** ((d - 1) / 2) * math.gamma((k + 1) / 2) / math.gamma((k + d) / 2)


class FrozenMap(Mapping):
    """An immutable, hashable mapping (used for the optional [grid] and [dsmc] tables)."""

    __slots__ = ("_d",)

    def __init__(self, data: Mapping | None = None):
        object.__setattr__(self, "_d", dict(data or {}))

    def __getitem__(self, key):
        return self._d[key]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def __hash__(self):
        return hash(tuple(sorted(self._d.items())))

    def __eq__(self, other):
        return isinstance(other, Mapping) and dict(self._d) == dict(other)

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMap is immutable")

    def __repr__(self):
        return f"FrozenMap({self._d!r})"


# --------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class Species:
    """One species: mass ``m_i``, diameter ``s_i``, absolute number density ``n_i`` (reduced units)."""

    name: str
    mass: float
    diameter: float
    density: float


@dataclass(frozen=True)
class Bath:
    """Heat bath (PHYSICS.md section 4).

    recipe: "1" (friction gamma/m_i), "2" (friction beta), "white_noise" or "none".
    rate: gamma (recipe 1) or beta (recipe 2), 1/time; 0.0 otherwise.
    temperature: T_b (for white noise / none: the reference temperature, default 1).
    noise: white noise only, ``xi_i^2`` per species (velocity^2 / time).
    """

    recipe: str
    rate: float
    temperature: float
    noise: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Scene:
    """A validated homogeneous scene. Build it with :meth:`from_dict` or :func:`load_scene`."""

    name: str
    dimension: int
    species: tuple[Species, ...]
    restitution_matrix: tuple[tuple[float, ...], ...]
    bath: Bath
    collision_time: float | None = None
    grid: FrozenMap = field(default_factory=FrozenMap)
    dsmc: FrozenMap = field(default_factory=FrozenMap)
    description: str = ""

    # ---- derived quantities (fresh float64 copies) ----
    @property
    def n_species(self) -> int:
        return len(self.species)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.species)

    @property
    def masses(self) -> np.ndarray:
        return np.array([s.mass for s in self.species], dtype=np.float64)

    @property
    def diameters(self) -> np.ndarray:
        return np.array([s.diameter for s in self.species], dtype=np.float64)

    @property
    def densities(self) -> np.ndarray:
        return np.array([s.density for s in self.species], dtype=np.float64)

    @property
    def concentrations(self) -> np.ndarray:
        n = self.densities
        return n / n.sum()

    @property
    def restitution(self) -> np.ndarray:
        return np.array(self.restitution_matrix, dtype=np.float64)

    @property
    def sigma(self) -> np.ndarray:
        """Contact distances ``sigma_ij = (s_i + s_j)/2``."""
        s = self.diameters
        return 0.5 * (s[:, None] + s[None, :])

    @property
    def bath_temperature(self) -> float:
        return float(self.bath.temperature)

    @property
    def friction(self) -> np.ndarray:
        """``beta_i`` (1/time): recipe 1 gamma/m_i, recipe 2 beta, otherwise 0 (PHYSICS.md 4)."""
        m = self.masses
        if self.bath.recipe == "1":
            return self.bath.rate / m
        if self.bath.recipe == "2":
            return np.full_like(m, self.bath.rate)
        return np.zeros_like(m)

    @property
    def diffusion(self) -> np.ndarray:
        """``D_i`` (velocity^2/time): ``beta_i T_b / m_i``; white noise ``xi_i^2/2``; none 0."""
        if self.bath.recipe == "white_noise":
            return 0.5 * np.array(self.bath.noise, dtype=np.float64)
        return self.friction * self.bath_temperature / self.masses

    def mean_free_time(self) -> float:
        """Mean free time ``tau_c`` at ``T_b`` (PHYSICS.md section 7), in reduced time units."""
        return _mean_free_time(self.dimension, self.masses, self.diameters, self.densities,
                               self.bath_temperature)

    # ---- serialisation ----
    def to_dict(self) -> dict:
        """TOML-shaped dict that round-trips through :meth:`from_dict` (absolute densities)."""
        system: dict[str, Any] = {"dimension": self.dimension}
        if self.collision_time is not None:
            system["collision_time"] = self.collision_time
        a = self.restitution
        if np.all(a == a[0, 0]):
            rest: Any = float(a[0, 0])
        else:
            rest = [list(map(float, row)) for row in self.restitution_matrix]
        recipe: Any = int(self.bath.recipe) if self.bath.recipe in ("1", "2") else self.bath.recipe
        bath: dict[str, Any] = {"recipe": recipe, "temperature": self.bath.temperature}
        if self.bath.recipe in ("1", "2"):
            bath["rate"] = self.bath.rate
        if self.bath.noise is not None:
            bath["noise"] = list(self.bath.noise)
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        d.update({
            "system": system,
            "species": [{"name": s.name, "mass": s.mass, "diameter": s.diameter,
                         "density": s.density} for s in self.species],
            "collisions": {"restitution": rest},
            "bath": bath,
        })
        if self.grid:
            d["grid"] = dict(self.grid)
        if self.dsmc:
            d["dsmc"] = dict(self.dsmc)
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    def to_toml(self) -> str:
        """The scene as TOML text (loadable with :func:`load_scene`)."""
        return _to_toml(self.to_dict())

    @classmethod
    def from_dict(cls, d: Mapping, name: str = "scene") -> "Scene":
        """Validate a TOML-shaped mapping and build a Scene (raises :class:`SceneError`)."""
        return _build(d, name)

    def with_field(self, path: str, value) -> "Scene":
        """A copy with one field changed (sweep helper); the result is re-validated.

        Paths: "collisions.restitution" (alias "alpha"), "bath.rate" (alias "beta", "gamma"),
        "tau_b" (sets rate = 1/value), "bath.temperature", "bath.recipe", "bath.noise",
        "system.dimension", "system.collision_time" (alias "collision_time"),
        "species[i].mass|diameter|density|name" (i zero-based, or a species name),
        "mass_ratio" (sets m_2 = m_1 / value, keeping m_1 as in the paper's DSMC),
        "diameter_ratio" (s_2 = s_1 / value),
        "grid.<key>", "dsmc.<key>", "name".  With a collision_time the densities are
        rescaled again after the change (concentrations kept).
        """
        return self.with_fields({path: value})

    def with_fields(self, changes: Mapping) -> "Scene":
        """A copy with several fields changed at once (paths as in :meth:`with_field`), validated
        once at the end (e.g. ``{"bath.recipe": "white_noise", "bath.noise": [1, 1]}``)."""
        d = copy.deepcopy(self.to_dict())
        for path, value in changes.items():
            _set_path(d, path, value, self)
        return _build(d, d.get("name", self.name))


# --------------------------------------------------------------------------- helpers
def _mean_free_time(dim, masses, diameters, densities, temperature) -> float:
    sig = 0.5 * (diameters[:, None] + diameters[None, :])
    gbar = (np.sqrt(2.0 * temperature * (1.0 / masses[:, None] + 1.0 / masses[None, :]))
            * math.gamma((dim + 1) / 2) / math.gamma(dim / 2))
    x = densities / densities.sum()
    rate = float(np.sum(x[:, None] * densities[None, :] * sig ** (dim - 1)
                        * angular_b(1, dim) * gbar))
    return 1.0 / rate


def _fmt(v) -> str:
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."


def _err(fieldname: str, value, allowed: str) -> SceneError:
    return SceneError(f"{fieldname} = {_fmt(value)}: {allowed}")


def _number(d: Mapping, key: str, fieldname: str, *, lo=None, lo_open=True, hi=None,
            hi_open=False, default=None, required=True, integer=False) -> Any:
    if key not in d:
        if required and default is None:
            raise SceneError(f"{fieldname}: missing (required{_range_text(lo, lo_open, hi, hi_open, integer)})")
        return default
    return _check_number(d[key], fieldname, lo=lo, lo_open=lo_open, hi=hi, hi_open=hi_open,
                         integer=integer)


def _range_text(lo, lo_open, hi, hi_open, integer) -> str:
    if lo is None and hi is None:
        return ""
    left = "(" if (lo_open or lo is None) else "["
    right = ")" if (hi_open or hi is None) else "]"
    kind = "integer" if integer else "number"
    return (f"; allowed range {left}{'-inf' if lo is None else _g(lo)}, "
            f"{'inf' if hi is None else _g(hi)}{right} ({kind})")


def _g(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _check_number(v, fieldname, *, lo=None, lo_open=True, hi=None, hi_open=False, integer=False):
    rng = _range_text(lo, lo_open, hi, hi_open, integer) or "; expected a finite number"
    rng = rng.lstrip("; ")
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise _err(fieldname, v, f"not a number; {rng}")
    if integer:
        if isinstance(v, (float, np.floating)):
            if not math.isfinite(v) or v != int(v):
                raise _err(fieldname, v, f"not an integer; {rng}")
        v = int(v)
    else:
        v = float(v)
        if not math.isfinite(v):
            raise _err(fieldname, v, f"must be finite; {rng}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise _err(fieldname, v, f"out of range; {rng}")
    if hi is not None and (v > hi or (hi_open and v == hi)):
        raise _err(fieldname, v, f"out of range; {rng}")
    return v


def _check_keys(table, allowed, where: str):
    if not isinstance(table, Mapping):
        raise _err(where, table, "must be a table")
    for k in table:
        if k not in allowed:
            raise SceneError(f"{where}.{k}: unknown key {k!r}; allowed keys: {', '.join(allowed)}"
                             if where else
                             f"{k}: unknown key {k!r}; allowed keys: {', '.join(allowed)}")


# Optional numeric-settings tables: key -> (kind, lower bound, lower-bound open?)
GRID_KEYS = {
    "preset": ("str", None, None), "points": ("int", 4, False), "tail_depth": ("float", 0.0, True),
    "c_max": ("float", 0.0, True), "quadrature": ("int", 1, False),
    "tolerance": ("float", 0.0, True), "max_iterations": ("int", 1, False),
    "representation": ("str", None, None), "randomisations": ("int", 1, False),
    "seed": ("int", 0, False),
}
DSMC_KEYS = {
    "particles": ("int", 1, False), "time": ("float", 0.0, True), "seed": ("int", 0, False),
    "burn_in": ("float", 0.0, False), "sample_interval": ("float", 0.0, True),
    "batches": ("int", 1, False), "chunks": ("int", 1, False),
}
TOP_KEYS = ("name", "description", "system", "species", "collisions", "bath", "grid", "dsmc")
SYSTEM_KEYS = ("dimension", "collision_time")
SPECIES_KEYS = ("name", "mass", "diameter", "density", "concentration")
COLLISION_KEYS = ("restitution",)
BATH_KEYS = ("recipe", "rate", "temperature", "noise")


def _settings(table, spec, where) -> FrozenMap:
    if table is None:
        return FrozenMap()
    _check_keys(table, tuple(spec), where)
    out = {}
    for k, v in table.items():
        kind, lo, lo_open = spec[k]
        f = f"{where}.{k}"
        if kind == "str":
            if not isinstance(v, str) or not v:
                raise _err(f, v, "must be a non-empty string")
            out[k] = v
        else:
            out[k] = _check_number(v, f, lo=lo, lo_open=lo_open, integer=(kind == "int"))
    return FrozenMap(out)


def _name_ok(s) -> bool:
    return isinstance(s, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-.+]{0,63}", s) is not None


def _build(d: Mapping, name: str) -> Scene:
    if not isinstance(d, Mapping):
        raise _err("scene", d, "must be a table (TOML document)")
    _check_keys(d, TOP_KEYS, "")
    name = d.get("name", name)
    if not isinstance(name, str) or not name.strip() or "\n" in name:
        raise _err("name", name, "must be a non-empty one-line string")
    description = d.get("description", "")
    if not isinstance(description, str):
        raise _err("description", description, "must be a string")
    description = " ".join(description.split())

    system = d.get("system", {})
    _check_keys(system, SYSTEM_KEYS, "system")
    dim = system.get("dimension", 2)
    if isinstance(dim, bool) or not isinstance(dim, (int, float)) or dim != dim:
        raise _err("system.dimension", dim, "allowed values: 2 (disks) or 3 (spheres)")
    if dim not in (2, 3):
        raise _err("system.dimension", dim, "allowed values: 2 (disks) or 3 (spheres)")
    dim = int(dim)
    tau_c = _number(system, "collision_time", "system.collision_time", lo=0.0, required=False)

    raw_species = d.get("species")
    if raw_species is None:
        raise SceneError("species: missing; need at least one [[species]] table")
    if not isinstance(raw_species, (list, tuple)) or len(raw_species) == 0:
        raise _err("species", raw_species, "need a non-empty array of [[species]] tables")
    if len(raw_species) > 64:
        raise _err("species", f"{len(raw_species)} species", "allowed range 1 to 64 species")
    names, m, s, n = [], [], [], []
    for i, sp in enumerate(raw_species):
        w = f"species[{i}]"
        _check_keys(sp, SPECIES_KEYS, w)
        nm = sp.get("name", f"s{i + 1}")
        if not _name_ok(nm):
            raise _err(f"{w}.name", nm, "must be an identifier-like string (letters, digits, _-.+)")
        if nm in names:
            raise _err(f"{w}.name", nm, "species names must be unique")
        names.append(nm)
        m.append(_number(sp, "mass", f"{w}.mass", lo=0.0))
        s.append(_number(sp, "diameter", f"{w}.diameter", lo=0.0))
        if "density" in sp and "concentration" in sp:
            raise SceneError(f"{w}: give density or concentration, not both")
        if "concentration" in sp:
            if tau_c is None:
                raise _err(f"{w}.concentration", sp["concentration"],
                           "only allowed with [system] collision_time (else give density)")
            n.append(_number(sp, "concentration", f"{w}.concentration", lo=0.0))
        else:
            n.append(_number(sp, "density", f"{w}.density", lo=0.0))
    S = len(names)
    m, s, n = (np.array(v, dtype=np.float64) for v in (m, s, n))

    coll = d.get("collisions", None)
    if coll is None:
        raise SceneError("collisions.restitution: missing (number or symmetric matrix in (0, 1])")
    _check_keys(coll, COLLISION_KEYS, "collisions")
    if "restitution" not in coll:
        raise SceneError("collisions.restitution: missing (number or symmetric matrix in (0, 1])")
    alpha = _restitution(coll["restitution"], S)

    bath = _bath(d.get("bath"), S)

    if tau_c is not None:
        current = _mean_free_time(dim, m, s, n, bath.temperature)
        scale = current / tau_c
        if abs(scale - 1.0) > 1e-13:
            n = n * scale
        if not np.all(np.isfinite(n)) or np.any(n <= 0):
            raise _err("system.collision_time", tau_c, "gives non-finite densities")

    species = tuple(Species(names[i], float(m[i]), float(s[i]), float(n[i])) for i in range(S))
    return Scene(name=name, dimension=dim, species=species, restitution_matrix=alpha, bath=bath,
                 collision_time=tau_c, grid=_settings(d.get("grid"), GRID_KEYS, "grid"),
                 dsmc=_settings(d.get("dsmc"), DSMC_KEYS, "dsmc"), description=description)


def _restitution(r, S) -> tuple[tuple[float, ...], ...]:
    f = "collisions.restitution"
    if isinstance(r, (list, tuple)):
        if len(r) != S or not all(isinstance(row, (list, tuple)) and len(row) == S for row in r):
            rows = ["scalar" if not isinstance(row, (list, tuple)) else str(len(row)) for row in r]
            raise _err(f, r, f"wrong matrix shape ({len(r)} rows of length {'/'.join(rows) or '-'});"
                             f" need a number or a symmetric {S}x{S} matrix for {S} species")
        a = [[_check_number(r[i][j], f"{f}[{i}][{j}]", lo=0.0, hi=1.0) for j in range(S)]
             for i in range(S)]
        for i in range(S):
            for j in range(i + 1, S):
                if a[i][j] != a[j][i]:
                    raise _err(f, r, f"not symmetric: [{i}][{j}] = {a[i][j]!r} but "
                                     f"[{j}][{i}] = {a[j][i]!r}; need a symmetric {S}x{S} matrix in (0, 1]")
        return tuple(tuple(row) for row in a)
    v = _check_number(r, f, lo=0.0, hi=1.0)
    return tuple(tuple(v for _ in range(S)) for _ in range(S))


def _bath(b, S) -> Bath:
    if b is None:
        raise SceneError("bath: missing; need a [bath] table with recipe = 1, 2, "
                         "'white_noise' or 'none'")
    _check_keys(b, BATH_KEYS, "bath")
    if "recipe" not in b:
        raise SceneError("bath.recipe: missing; allowed values: 1, 2, 'white_noise', 'none'")
    rec = b["recipe"]
    if isinstance(rec, bool) or not isinstance(rec, (int, str)) or str(rec) not in RECIPES:
        raise _err("bath.recipe", rec, "unknown recipe; allowed values: 1, 2, 'white_noise', 'none'")
    rec = str(rec)
    temp = _number(b, "temperature", "bath.temperature", lo=0.0, default=1.0, required=False)
    if rec in ("1", "2"):
        rate = _number(b, "rate", "bath.rate", lo=0.0)
    else:
        if "rate" in b:
            raise _err("bath.rate", b["rate"], f"not used by recipe {rec!r} (only recipes 1 and 2)")
        rate = 0.0
    noise = None
    if rec == "white_noise":
        if "noise" not in b:
            raise SceneError(f"bath.noise: missing; white noise needs xi_i^2 per species "
                             f"({S} numbers, or one for all) in [0, inf), not all zero")
        raw = b["noise"]
        if isinstance(raw, (list, tuple)):
            if len(raw) != S:
                raise _err("bath.noise", raw, f"wrong length {len(raw)}; need {S} values")
            vals = [_check_number(v, f"bath.noise[{i}]", lo=0.0, lo_open=False)
                    for i, v in enumerate(raw)]
        else:
            vals = [_check_number(raw, "bath.noise", lo=0.0, lo_open=False)] * S
        if not any(v > 0 for v in vals):
            raise _err("bath.noise", raw, "all zero; at least one xi_i^2 must be > 0")
        noise = tuple(vals)
    elif "noise" in b:
        raise _err("bath.noise", b["noise"], "only used by recipe 'white_noise'")
    return Bath(recipe=rec, rate=rate, temperature=temp, noise=noise)


_SPECIES_PATH = re.compile(r"species\[([^\]]+)\]\.(\w+)$")
_ALIASES = {"alpha": "collisions.restitution", "restitution": "collisions.restitution",
            "beta": "bath.rate", "gamma": "bath.rate", "rate": "bath.rate",
            "collision_time": "system.collision_time", "dimension": "system.dimension",
            "temperature": "bath.temperature", "recipe": "bath.recipe", "noise": "bath.noise"}


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _set_path(d: dict, path: str, value, scene: Scene) -> None:
    value = _plain(value)
    path = _ALIASES.get(path, path)
    if path == "tau_b":
        v = _check_number(value, "tau_b", lo=0.0)
        d["bath"]["rate"] = 1.0 / v
        return
    if path in ("mass_ratio", "diameter_ratio"):
        if scene.n_species < 2:
            raise SceneError(f"{path}: needs at least 2 species")
        v = _check_number(value, path, lo=0.0)
        key = "mass" if path == "mass_ratio" else "diameter"
        d["species"][1][key] = d["species"][0][key] / v
        return
    mt = _SPECIES_PATH.match(path)
    if mt:
        idx, key = mt.groups()
        if idx in scene.names:
            i = scene.names.index(idx)
        else:
            try:
                i = int(idx)
            except ValueError:
                raise _err(path, idx, f"unknown species; known: {', '.join(scene.names)}") from None
            if not -scene.n_species <= i < scene.n_species:
                raise _err(path, i, f"species index out of range 0..{scene.n_species - 1}")
        if key not in SPECIES_KEYS:
            raise SceneError(f"{path}: unknown species key {key!r}; allowed: {', '.join(SPECIES_KEYS)}")
        sp = d["species"][i]
        if key == "concentration":
            sp.pop("density", None)
        sp[key] = value
        return
    if path == "name":
        d["name"] = value
        return
    parts = path.split(".")
    if len(parts) != 2 or parts[0] not in ("system", "collisions", "bath", "grid", "dsmc"):
        raise SceneError(f"{path}: unknown field path; use e.g. collisions.restitution, bath.rate, "
                         f"species[0].mass, system.collision_time, mass_ratio, tau_b")
    table, key = parts
    d.setdefault(table, {})
    if value is None:
        d[table].pop(key, None)
    else:
        d[table][key] = value
    if table == "bath" and key == "recipe":
        if str(value) not in ("1", "2"):
            d["bath"].pop("rate", None)
        if str(value) != "white_noise":
            d["bath"].pop("noise", None)


# --------------------------------------------------------------------------- TOML I/O
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _to_toml(d: dict) -> str:
    lines = []
    for k in ("name", "description"):
        if k in d:
            lines.append(f"{k} = {_toml_value(d[k])}")
    for table in ("system", "collisions", "bath", "grid", "dsmc"):
        if table in d:
            lines.append(f"\n[{table}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in d[table].items()]
    for sp in d.get("species", []):
        lines.append("\n[[species]]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in sp.items()]
    return "\n".join(lines) + "\n"


def _builtin_dir():
    return resources.files("kinetic").joinpath("scenes")


def builtin_scenes() -> dict[str, str]:
    """Built-in scene names mapped to their one-line descriptions (kinetic/scenes/*.toml;
    files whose name contains "sweep" are built-in sweeps, not scenes)."""
    out = {}
    for entry in sorted(_builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml") and "sweep" not in entry.name:
            try:
                desc = tomllib.loads(entry.read_text(encoding="utf-8")).get("description", "")
            except tomllib.TOMLDecodeError:
                desc = "(unreadable)"
            out[entry.name[:-5]] = " ".join(str(desc).split())
    return out


def _parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{where}: not valid TOML ({' '.join(str(exc).split())})") from None


def load_scene(path_or_name: str | os.PathLike | None = None) -> Scene:
    """Load a scene from a TOML file path or a built-in name (None: :data:`DEFAULT_SCENE`)."""
    if isinstance(path_or_name, Scene):
        return path_or_name
    if path_or_name is None:
        path_or_name = DEFAULT_SCENE
    p = Path(os.fspath(path_or_name))
    key = str(path_or_name)
    if not p.is_file() and re.fullmatch(r"[A-Za-z0-9_\-]+", key):
        entry = _builtin_dir().joinpath(f"{key}.toml")
        if entry.is_file():
            return _build(_parse_toml(entry.read_text(encoding="utf-8"), f"built-in scene {key}"),
                          key)
        raise SceneError(f"scene = {key!r}: no such file or built-in scene; built-ins: "
                         f"{', '.join(builtin_scenes())}")
    if not p.is_file():
        raise SceneError(f"scene = {key!r}: no such file")
    try:
        raw = p.read_bytes()
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(f"scene file {key}: not valid TOML (not UTF-8 text)") from None
    except OSError as exc:
        raise SceneError(f"scene file {key}: cannot read ({exc.strerror})") from None
    return _build(_parse_toml(text, f"scene file {key}"), p.stem)
