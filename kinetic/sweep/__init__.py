"""Parameter sweeps: a base scene, axes over scene fields, one or more methods.

``model`` (the sweep file format and validation), ``tasks`` (point files, resume, engines),
``schedule`` (the continuation tree and the order tasks are handed to an engine),
``continuation`` (a point's start from its neighbours' solutions), ``assemble`` (one dataset
with the sweep axes as coordinates).
"""
from .assemble import assemble
from .model import Axis, Sweep, builtin_sweeps, load_sweep, point_seed, sweep_from_dict
from .tasks import SweepSummary, make_tasks, run_sweep, work_folder

__all__ = ["Axis", "Sweep", "load_sweep", "builtin_sweeps", "sweep_from_dict", "run_sweep",
           "assemble", "point_seed", "make_tasks", "work_folder", "SweepSummary"]
