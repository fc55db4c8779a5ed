"""The relaxation method as the registry runs it: the time-dependent homogeneous equation on
radial grids from the scene's ``[initial]`` state (:func:`kinetic.relaxation.relax`)."""
from __future__ import annotations

__all__ = ["run"]


def run(scene, time=None, output_times=None, preset=None, progress=None, steady_tol=None,
        errors=True):
    """Relax ``scene`` to ``time`` (reduced units; required).  progress: None/False (none),
    True (a line on stderr) or callable(t, t_end, temperatures); errors: the time series' error
    bars from a coarser companion relaxation (:mod:`kinetic.relax_error`; False skips it)."""
    from ..errors import SolverError
    if time is None:
        raise SolverError("method 'relax' needs time = the end of the run (reduced units)")
    from ..relaxation import progress_printer, relax
    if progress is True:
        progress = progress_printer()
    elif progress is False:
        progress = None
    preset = preset or (scene.grid or {}).get("preset", "standard")
    return relax(scene, float(time), output_times=output_times, preset=preset,
                 progress=progress, steady_tol=steady_tol, errors=bool(errors))
