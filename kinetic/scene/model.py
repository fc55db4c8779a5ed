"""The scene model: frozen tables of a granular mixture (species, collisions, bath, space).

Physics and notation: ``docs/physics.md``.  Units are reduced: bath temperature ``T_b``, a
reference mass and a reference diameter set the scale; time follows from them.  Densities are
number densities ``n_i`` (per unit area in 2-D, per unit volume in 3-D).  Build scenes with
:meth:`Scene.from_dict` or :func:`kinetic.scene.load_scene`; validation lives in
:mod:`kinetic.scene.parse`.
"""
from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..physics import bath_coefficients, mean_free_time
from .frozen import FrozenMap
from .initial import Initial, initial_to_dict
from .parse import scene_fields
from .paths import set_path
from .space import CollisionRule, Space, rule_to_dict, space_to_dict
from .tables import Bath, Species
from .toml_text import to_toml

__all__ = ["Scene"]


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
    space: Space | None = None                # positions: only spatial scenes have them
    collision_rule: CollisionRule = CollisionRule()
    initial: Initial | None = None            # initial state of time-dependent methods

    @property
    def spatial(self) -> bool:
        """True when the scene has positions (a ``[space]`` table)."""
        return self.space is not None

    @property
    def anisotropic(self) -> bool:
        """True when the scene needs more than isotropic f_i(|v|): per-axis bath temperatures,
        a force on a species, or an anisotropic or drifting initial state."""
        return (self.bath.axis_temperatures is not None
                or any(s.force is not None for s in self.species)
                or (self.initial is not None and self.initial.anisotropic))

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
        """``beta_i`` (1/time): recipe 1 gamma/m_i, recipe 2 beta, otherwise 0."""
        return bath_coefficients(self.bath.recipe, self.bath.rate, self.bath_temperature,
                                 self.masses, self.bath.noise)[0]

    @property
    def diffusion(self) -> np.ndarray:
        """``D_i`` (velocity^2/time): ``beta_i T_b / m_i``; white noise ``xi_i^2/2``; none 0."""
        return bath_coefficients(self.bath.recipe, self.bath.rate, self.bath_temperature,
                                 self.masses, self.bath.noise)[1]

    def mean_free_time(self) -> float:
        """Mean free time ``tau_c`` at ``T_b`` (docs/physics.md#units), reduced time units."""
        return mean_free_time(self.dimension, self.masses, self.diameters, self.densities,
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
        recipe: Any = int(self.bath.recipe) if self.bath.has_friction else self.bath.recipe
        bath: dict[str, Any] = {"recipe": recipe, "temperature": (
            list(self.bath.axis_temperatures) if self.bath.axis_temperatures is not None
            else self.bath.temperature)}
        if self.bath.has_friction:
            bath["rate"] = self.bath.rate
        if self.bath.noise is not None:
            bath["noise"] = list(self.bath.noise)
        d: dict[str, Any] = {"name": self.name}
        if self.description:
            d["description"] = self.description
        d.update({
            "system": system,
            "species": [_species_dict(s, self.space is not None) for s in self.species],
            "collisions": {"restitution": rest, **rule_to_dict(self.collision_rule)},
            "bath": bath,
        })
        if self.grid:
            d["grid"] = dict(self.grid)
        if self.dsmc:
            d["dsmc"] = dict(self.dsmc)
        if self.space is not None:
            d["space"] = space_to_dict(self.space)
        if self.initial is not None:
            d["initial"] = initial_to_dict(self.initial)
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    def to_toml(self) -> str:
        """The scene as TOML text (loadable with :func:`load_scene`)."""
        return to_toml(self.to_dict())

    @classmethod
    def from_dict(cls, d: Mapping, name: str = "scene") -> "Scene":
        """Validate a TOML-shaped mapping and build a Scene (raises :class:`SceneError`)."""
        return cls(**scene_fields(d, name))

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
            set_path(d, path, value, self)
        return type(self)(**scene_fields(d, d.get("name", self.name)))



def _species_dict(s: Species, spatial: bool) -> dict:
    d: dict[str, Any] = {"name": s.name, "mass": s.mass, "diameter": s.diameter}
    if spatial and s.number is not None:
        d["number"] = s.number
    else:
        d["density"] = s.density
    if s.force is not None:
        d["force"] = list(s.force)
    return d
