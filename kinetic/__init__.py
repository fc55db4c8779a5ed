"""kinetic: steady states of the driven homogeneous Boltzmann equation for granular mixtures.

Grid solver, DSMC cross-check (``dsmc_check``) and the Maxwellian closure, sharing one scene
format (:mod:`kinetic.scene`) and one output schema (:mod:`kinetic.dataset`).
Physics: shared/PHYSICS.md.
"""
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("kinetic")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

from .scene import DEFAULT_SCENE, Scene, SceneError, builtin_scenes, load_scene  # noqa: E402

__all__ = ["__version__", "Scene", "SceneError", "load_scene", "builtin_scenes", "DEFAULT_SCENE"]
