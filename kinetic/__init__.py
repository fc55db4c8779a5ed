"""kinetic: kinetic theory of driven granular mixtures (grid solver, DSMC, Maxwellian closure).

The front door is :func:`kinetic.solve` (``kinetic.api``); scenes come from
:func:`kinetic.load_scene`.  Both are imported on first use, so ``import kinetic`` is cheap.
Methods: :data:`kinetic.methods.METHODS`; physics and numerics: ``docs/``.
"""
from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("kinetic")
except _metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

__all__ = ["__version__", "solve", "Scene", "SceneError", "SolverError", "load_scene",
           "builtin_scenes", "DEFAULT_SCENE"]

_LAZY = {"solve": "kinetic.api", "Scene": "kinetic.scene", "load_scene": "kinetic.scene",
         "builtin_scenes": "kinetic.scene", "DEFAULT_SCENE": "kinetic.scene",
         "SceneError": "kinetic.errors", "SolverError": "kinetic.errors"}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'kinetic' has no attribute {name!r}")
