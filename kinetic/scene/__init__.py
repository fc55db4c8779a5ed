"""Scenes: the validated, frozen description of a granular mixture, shared by every method.

A scene is a TOML file (format in README.md) or the equivalent :class:`Scene` object:
``model`` (the frozen tables), ``parse`` (validation), ``space`` and ``initial`` (the optional
tables of spatial and time-dependent scenes), ``paths`` (the ``--set`` language), ``files``
(built-ins, loading, TOML output).  Every validation failure raises :class:`SceneError` with a
one-line message that names the field, the offending value and the allowed range.
"""
from ..errors import SceneError
from ..physics import RECIPES, angular_b
from .files import DEFAULT_SCENE, builtin_dir, builtin_scenes, load_scene
from .frozen import FrozenMap
from .initial import Initial
from .model import Scene
from .tables import Bath, Species
from .paths import apply_overrides, parse_overrides, parse_value
from .space import CollisionRule, Space, Wall

__all__ = [
    "SceneError", "Species", "Bath", "Scene", "FrozenMap", "Space", "Wall", "CollisionRule",
    "Initial", "load_scene", "builtin_scenes", "builtin_dir", "DEFAULT_SCENE", "angular_b",
    "RECIPES", "apply_overrides", "parse_overrides", "parse_value",
]
