"""The grid method as the registry runs it: options resolved from the call and the scene's
``[grid]`` table in one place (:func:`kinetic.grid.presets.scene_options`), then the solver."""
from __future__ import annotations

__all__ = ["run"]


def run(scene, preset=None, points=None, progress=None, **options):
    """Grid steady state of ``scene`` (see :func:`kinetic.methods.grid.solve` for options).

    progress: None or False (none), True (Newton steps on stderr) or callable(stage, step,
    residual)."""
    from ..grid.presets import scene_options
    from .grid import solve

    preset, over = scene_options(scene, preset, points, **options)
    if progress is True:
        from ..progress import newton_printer
        progress = newton_printer()
    elif progress is False:
        progress = None
    return solve(scene, preset=preset, progress=progress, **over)
