"""The front door: ``kinetic.solve(scene, method="grid", **options) -> xarray.Dataset``.

``scene``: a :class:`kinetic.scene.Scene`, a TOML path or a built-in name (None: the default
scene).  ``method``: a name of :data:`kinetic.methods.METHODS` ("closure", "grid", "dsmc", ...).
Options are the method's own (``Method.options``; e.g. ``preset`` and ``points`` for the grid,
``particles``, ``time`` and ``seed`` for the DSMC); unknown options raise
:class:`kinetic.errors.SolverError`, bad scenes :class:`kinetic.errors.SceneError`.
"""
from __future__ import annotations

import time as _time

__all__ = ["solve", "solve_or_fail", "failed_dataset"]


def _scene(scene):
    from .scene import Scene, load_scene
    return scene if isinstance(scene, Scene) else load_scene(scene)


def solve(scene=None, method: str = "grid", **options):
    """Run ``method`` on ``scene``; returns its dataset in the shared schema."""
    from .methods import get
    return get(method).run(_scene(scene), **options)


def failed_dataset(scene, method: str, message: str, wall: float = 0.0):
    """A dataset with only the scene, status 2 (failed) and the message."""
    from .dataset import STATUS_FAILED, new_dataset, set_status, set_var
    ds = new_dataset(scene, method)
    set_var(ds, "wall_time", (), wall)
    set_status(ds, STATUS_FAILED, message)
    return ds


def solve_or_fail(scene, method: str, **options):
    """:func:`solve`, but a failure caused by the scene or the options (SceneError,
    SolverError, ValueError of a method's argument checks, an arithmetic error) comes back as
    a failed dataset that names it; programming errors propagate.  Used where one failing
    point must not stop the others (compare, sweep)."""
    from .errors import SolverError
    from .methods import get
    t0 = _time.perf_counter()
    try:
        m = get(method)
        return m.runner()(scene, **m.select(options))
    except (ValueError, ArithmeticError) as exc:
        text = (f"{method}: {exc}" if isinstance(exc, SolverError)
                else f"{method}: {type(exc).__name__}: {exc}")
        return failed_dataset(scene, method, text, _time.perf_counter() - t0)
