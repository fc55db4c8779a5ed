"""Space and collision-rule tables of a scene: ``[space]`` (box, boundaries, gravity, walls) and
the rule keys of ``[collisions]``.

Only spatial scenes have a ``[space]`` table; their species give a particle ``number`` instead
of a ``density`` (density = number / box volume).  Physics: ``docs/spatial.md`` (the paper's
periodic box of its Sec. III B and the vertical box of its Sec. IV).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import SceneError
from .checks import check_keys, check_number, field_error, get_number

__all__ = ["Wall", "Space", "CollisionRule", "parse_space", "parse_collision_rule",
           "space_to_dict", "rule_to_dict", "check_walls_bath", "SPACE_KEYS", "WALL_KEYS",
           "RULE_KEYS", "BOUNDARIES", "WALL_KINDS", "RULES"]

SPACE_KEYS = ("box", "boundaries", "gravity", "bottom_wall", "top_wall")
WALL_KEYS = ("kind", "temperature", "amplitude", "frequency", "restitution", "mass_aware")
RULE_KEYS = ("rule", "collision_time", "radius")
BOUNDARIES = ("periodic", "walls")
WALL_KINDS = ("thermal", "harmonic", "elastic")
RULES = ("hard_sphere", "fixed_rate")


@dataclass(frozen=True)
class Wall:
    """A wall bounding the last axis (y in 2-D).

    kind: "thermal" (temperature T_w), "harmonic" (Y_w(t) = A sin(omega t), restitution
    alpha_w) or "elastic".  mass_aware: thermal wall imposing T_w on every species (True) or
    the paper's printed mass-blind law (False).
    """

    kind: str
    temperature: float | None = None
    amplitude: float | None = None
    frequency: float | None = None
    restitution: float = 1.0
    mass_aware: bool = True


@dataclass(frozen=True)
class Space:
    """Box lengths ``L_k`` (one per axis), boundary kind per axis, gravity ``g`` along -y
    (the last axis), and the walls of a walled last axis."""

    box: tuple[float, ...]
    boundaries: tuple[str, ...]
    gravity: float = 0.0
    bottom_wall: Wall | None = None
    top_wall: Wall | None = None

    @property
    def volume(self) -> float:
        """Box area (2-D) or volume (3-D)."""
        return float(math.prod(self.box))


@dataclass(frozen=True)
class CollisionRule:
    """How DSMC selects collision partners.

    rule "hard_sphere": the Boltzmann hard-disk/sphere kernel sigma_ij^(d-1) B_1 |g|;
    rule "fixed_rate": the paper's rule, each particle collides with probability dt/tau_c per
    step (``collision_time`` tau_c) with a partner within ``radius`` r_B (None: any particle),
    chosen with probability proportional to |g|.
    """

    rule: str = "hard_sphere"
    collision_time: float | None = None
    radius: float | None = None


def parse_collision_rule(coll: Mapping) -> CollisionRule:
    """The rule keys of the ``[collisions]`` table (the caller checks the other keys)."""
    rule = coll.get("rule", "hard_sphere")
    if rule not in RULES:
        raise field_error("collisions.rule", rule, f"allowed values: {', '.join(RULES)}")
    if rule == "hard_sphere":
        for k in ("collision_time", "radius"):
            if k in coll:
                raise field_error(f"collisions.{k}", coll[k], "only used by rule 'fixed_rate'")
        return CollisionRule()
    tau = get_number(coll, "collision_time", "collisions.collision_time", lo=0.0)
    radius = get_number(coll, "radius", "collisions.radius", lo=0.0, required=False)
    return CollisionRule(rule, tau, radius)


#: keys each wall kind reads (any other key of WALL_KEYS is an error for that kind)
_WALL_KIND_KEYS = {"thermal": ("kind", "temperature", "mass_aware"),
                   "harmonic": ("kind", "amplitude", "frequency", "restitution"),
                   "elastic": ("kind",)}


def _wall(raw, where: str) -> Wall:
    """One wall table: the kind's own keys only, each in its range (thermal: T_w > 0;
    harmonic: A >= 0, omega > 0, alpha_w in (0, 1])."""
    check_keys(raw, WALL_KEYS, where)
    kind = raw.get("kind")
    if kind not in WALL_KINDS:
        raise field_error(f"{where}.kind", kind, f"allowed values: {', '.join(WALL_KINDS)}")
    for k in raw:
        if k not in _WALL_KIND_KEYS[kind]:
            raise field_error(f"{where}.{k}", raw[k], f"not used by a {kind} wall (its keys: "
                              f"{', '.join(_WALL_KIND_KEYS[kind])})")
    if kind == "thermal":
        mass_aware = raw.get("mass_aware", True)
        if not isinstance(mass_aware, bool):
            raise field_error(f"{where}.mass_aware", mass_aware, "must be true or false")
        t = get_number(raw, "temperature", f"{where}.temperature", lo=0.0)
        return Wall(kind, temperature=t, mass_aware=mass_aware)
    if kind == "harmonic":
        a = get_number(raw, "amplitude", f"{where}.amplitude", lo=0.0, lo_open=False)
        w = get_number(raw, "frequency", f"{where}.frequency", lo=0.0)
        r = get_number(raw, "restitution", f"{where}.restitution", lo=0.0, hi=1.0,
                       default=1.0, required=False)
        return Wall(kind, amplitude=a, frequency=w, restitution=r)
    return Wall(kind)


def _check_walls(box, walls) -> None:
    """Cross-checks of a walled last axis: the top wall is elastic (the only top wall the
    walled-box DSMC implements) and a harmonic bottom wall, which moves in [0, 2 A], stays
    below the top wall."""
    top = walls["top_wall"]
    if top.kind != "elastic":
        raise field_error("space.top_wall.kind", top.kind, "allowed values: elastic (only the "
                          "bottom wall may be thermal or vibrate)")
    bottom = walls["bottom_wall"]
    if bottom.kind == "harmonic" and not 2.0 * bottom.amplitude < box[-1]:
        raise field_error("space.bottom_wall.amplitude", bottom.amplitude,
                          f"the wall moves in [0, 2 A]; need 2 A < box[-1] = {box[-1]:g}")


def check_walls_bath(space: "Space | None", recipe: str) -> None:
    """A walled box is driven by its bottom wall only: the walled-box DSMC has no bath (its
    flight is the gravity parabola), so any recipe other than 'none' is refused."""
    if space is None or space.boundaries[-1] != "walls" or recipe == "none":
        return
    raise field_error("bath.recipe", recipe, "a box with walls is driven by its bottom wall; "
                      "allowed value with [space] walls: 'none'")


def parse_space(raw, dim: int) -> Space | None:
    """The ``[space]`` table (None when absent: a homogeneous scene)."""
    if raw is None:
        return None
    check_keys(raw, SPACE_KEYS, "space")
    box = raw.get("box")
    if not isinstance(box, (list, tuple)) or len(box) != dim:
        raise field_error("space.box", box, f"need {dim} box lengths (one per axis) for d = {dim}")
    box = tuple(check_number(v, f"space.box[{k}]", lo=0.0) for k, v in enumerate(box))
    bnd = raw.get("boundaries", "periodic")
    bnd = (bnd,) * dim if isinstance(bnd, str) else bnd
    if not isinstance(bnd, (list, tuple)) or len(bnd) != dim or \
            any(b not in BOUNDARIES for b in bnd):
        raise field_error("space.boundaries", raw.get("boundaries"),
                          f"one of {', '.join(BOUNDARIES)} for all axes, or a list of {dim}")
    if any(b == "walls" for b in bnd[:-1]):
        raise field_error("space.boundaries", list(bnd),
                          "only the last axis (y in 2-D, z in 3-D) may have walls")
    bnd = tuple(bnd)
    walled = bnd[-1] == "walls"
    gravity = get_number(raw, "gravity", "space.gravity", lo=0.0, lo_open=False, default=0.0,
                         required=False)
    if gravity > 0 and not walled:
        raise field_error("space.gravity", gravity, "gravity acts along the last axis, which "
                          "is periodic here; set boundaries = [..., 'walls'] or gravity = 0")
    walls = {}
    for key in ("bottom_wall", "top_wall"):
        if key in raw and not walled:
            raise field_error(f"space.{key}", dict(raw[key]) if isinstance(raw[key], Mapping)
                              else raw[key], "walls need boundaries = [..., 'walls']")
        if walled:
            walls[key] = _wall(raw.get(key, {"kind": "elastic"}), f"space.{key}")
    if walled:
        _check_walls(box, walls)
    return Space(box, bnd, gravity, walls.get("bottom_wall"), walls.get("top_wall"))


def space_to_dict(space: Space) -> dict[str, Any]:
    """TOML-shaped ``[space]`` table that :func:`parse_space` reads back."""
    d: dict[str, Any] = {"box": list(space.box), "boundaries": list(space.boundaries)}
    if space.gravity:
        d["gravity"] = space.gravity
    for key in ("bottom_wall", "top_wall"):
        w = getattr(space, key)
        if w is None:
            continue
        t: dict[str, Any] = {"kind": w.kind}
        if w.kind == "thermal":
            t["temperature"] = w.temperature
            if not w.mass_aware:
                t["mass_aware"] = False
        elif w.kind == "harmonic":
            t.update(amplitude=w.amplitude, frequency=w.frequency, restitution=w.restitution)
        d[key] = t
    return d


def rule_to_dict(rule: CollisionRule) -> dict[str, Any]:
    """The rule keys of ``[collisions]`` (empty for the default hard-sphere rule)."""
    if rule.rule == "hard_sphere":
        return {}
    d: dict[str, Any] = {"rule": rule.rule, "collision_time": rule.collision_time}
    if rule.radius is not None:
        d["radius"] = rule.radius
    return d


def species_number(sp: Mapping, where: str) -> int:
    """A spatial species' particle count ``number`` (a positive integer)."""
    if "density" in sp or "concentration" in sp:
        raise SceneError(f"{where}: spatial scenes give number (particle count), "
                         "not density or concentration")
    return get_number(sp, "number", f"{where}.number", lo=1, lo_open=False, integer=True)
