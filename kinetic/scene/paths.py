"""The field-path language of ``--set`` and sweeps: ``collisions.restitution``, ``species[1].mass``,
``tau_b``, ``mass_ratio``, ... applied to a scene's TOML-shaped dict, then re-validated.
"""
from __future__ import annotations

import re
import tomllib

import numpy as np

from ..errors import SceneError
from .checks import check_number, field_error
from .parse import SPECIES_KEYS

__all__ = ["set_path", "parse_value", "parse_overrides", "apply_overrides"]


def parse_value(text: str):
    """A ``--set`` value: TOML syntax (numbers, strings, arrays, booleans), else the raw text."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items) -> dict:
    """``["PATH=VALUE", ...]`` -> ``{PATH: value}`` (raises SceneError on a malformed item)."""
    changes = {}
    for item in items or []:
        if "=" not in item:
            raise SceneError(f"--set {item!r}: expected PATH=VALUE")
        k, v = item.split("=", 1)
        changes.pop(k.strip(), None)          # a repeated path takes the place of its last use
        changes[k.strip()] = parse_value(v.strip())
    return changes


def apply_overrides(scene, items):
    """``scene`` with the ``--set PATH=VALUE`` items applied (validated once at the end)."""
    changes = parse_overrides(items)
    return scene.with_fields(changes) if changes else scene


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


def set_path(d: dict, path: str, value, scene) -> None:
    value = _plain(value)
    path = _ALIASES.get(path, path)
    if path == "tau_b":
        v = check_number(value, "tau_b", lo=0.0)
        d["bath"]["rate"] = 1.0 / v
        return
    if path in ("mass_ratio", "diameter_ratio"):
        if scene.n_species < 2:
            raise SceneError(f"{path}: needs at least 2 species")
        v = check_number(value, path, lo=0.0)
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
                raise field_error(path, idx, f"unknown species; known: {', '.join(scene.names)}") from None
            if not -scene.n_species <= i < scene.n_species:
                raise SceneError(f"{path}: species index {i} out of range 0..{scene.n_species - 1}"
                                 f" (the scene has {scene.n_species} species: "
                                 f"{', '.join(scene.names)})")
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
    if len(parts) == 3 and parts[0] == "space" and parts[1] in ("bottom_wall", "top_wall"):
        # a wall's own key, e.g. space.bottom_wall.frequency (the scene checks the wall)
        space = d.setdefault("space", {})
        wall = dict(space.get(parts[1]) or {})
        if value is None:
            wall.pop(parts[2], None)
        else:
            wall[parts[2]] = value
        space[parts[1]] = wall
        return
    if len(parts) != 2 or parts[0] not in ("system", "collisions", "bath", "grid", "dsmc",
                                           "space", "initial"):
        raise SceneError(f"{path}: unknown field path; use e.g. collisions.restitution, bath.rate, "
                         f"species[0].mass, system.collision_time, mass_ratio, tau_b, "
                         f"space.bottom_wall.frequency")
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
