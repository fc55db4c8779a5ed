"""The relaxation method as the registry runs it: the time-dependent homogeneous equation on
radial grids from the scene's ``[initial]`` state (:func:`kinetic.relaxation.relax`), or, for
an anisotropic scene in d = 2 (per-axis bath temperatures, a force, an anisotropic or drifting
start), on Cartesian grids (:func:`kinetic.anisotropic_relax.relax`, presets
:data:`kinetic.anisotropic_relax.WORKING_PRESETS` only; error bars from
:mod:`kinetic.anisotropic_relax_error`)."""
from __future__ import annotations

__all__ = ["anisotropic_preset", "run"]


def anisotropic_preset(scene, preset=None) -> str:
    """The Cartesian relaxation preset for the anisotropic ``scene``: ``preset`` (default the
    first of :data:`kinetic.anisotropic_relax.WORKING_PRESETS`); SolverError, before any work,
    for a preset outside them or a scene the Cartesian relaxation does not treat."""
    from ..anisotropic_relax import PRESETS, WORKING_PRESETS
    from ..errors import SolverError
    if scene.spatial:
        raise SolverError("relax: spatial scenes need positions (DSMC only)")
    if scene.dimension != 2:
        raise SolverError(f"relax: anisotropic scenes in d = {scene.dimension}: the time "
                          "relaxation runs on the Cartesian grids of d = 2 only")
    name = preset if preset is not None else WORKING_PRESETS[0]
    if name not in WORKING_PRESETS:
        state = ("its steps collapse (kinetic.anisotropic_relax)" if name in PRESETS
                 else "unknown")
        raise SolverError(f"relax: preset {name!r} for an anisotropic scene: {state}; allowed "
                          f"are {', '.join(WORKING_PRESETS)}")
    return name


def run(scene, time=None, output_times=None, preset=None, progress=None, steady_tol=None,
        errors=True):
    """Relax ``scene`` to ``time`` (reduced units; required).  progress: None/False (none),
    True (a line on stderr) or callable(t, t_end, temperatures); errors: the time series' error
    bars from a coarser companion relaxation (:mod:`kinetic.relax_error`, on Cartesian grids
    :mod:`kinetic.anisotropic_relax_error`; False skips it)."""
    from ..errors import SolverError
    if time is None:
        raise SolverError("method 'relax' needs time = the end of the run (reduced units)")
    from ..relaxation import progress_printer, relax
    if progress is True:
        progress = progress_printer()
    elif progress is False:
        progress = None
    if scene.anisotropic:
        from ..anisotropic_relax import relax as cartesian_relax
        name = anisotropic_preset(scene, preset)
        return cartesian_relax(scene, float(time), output_times=output_times, preset=name,
                               progress=progress, steady_tol=steady_tol,
                               errors=bool(errors))
    preset = preset or (scene.grid or {}).get("preset", "standard")
    return relax(scene, float(time), output_times=output_times, preset=preset,
                 progress=progress, steady_tol=steady_tol, errors=bool(errors))
