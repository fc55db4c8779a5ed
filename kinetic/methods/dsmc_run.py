"""The DSMC method as the registry runs it: the homogeneous event-driven DSMC, or the spatial
DSMC for scenes with a ``[space]`` table, with the collision rule of the scene."""
from __future__ import annotations

__all__ = ["run", "runner_for"]


def runner_for(scene):
    """The DSMC driver function that treats ``scene``."""
    space = getattr(scene, "space", None)
    if space is not None and "walls" in space.boundaries:
        from dsmc_check.spatial.walled_driver import run
        return run
    if space is not None:
        from dsmc_check.spatial import run
        return run
    if getattr(scene, "collision_rule", None) is not None and \
            scene.collision_rule.rule == "fixed_rate":
        from dsmc_check.fixed_rate import run
        return run
    from dsmc_check.homogeneous import run
    return run


def run(scene, particles=None, time=None, seed=None, progress=None):
    """DSMC of ``scene``: particles (total), simulated time (reduced units), seed; None: the
    scene's ``[dsmc]`` table or the driver's defaults.  progress: show a bar (None: on a TTY)."""
    if callable(progress):
        progress = True
    return runner_for(scene)(scene, particles=particles, time=time, seed=seed,
                             progress=progress)
