"""``kinetic run``: the grid solver on a scene (the default scene if none)."""
from __future__ import annotations

import sys

from .common import (EXIT_NOT_CONVERGED, EXIT_OK, UserError, check_output, progress_enabled,
                     write_result)

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    from ..grid.presets import PRESETS
    p.add_argument("--preset", default=None, choices=tuple(PRESETS),
                   help=f"accuracy preset: {', '.join(PRESETS)} (default: the scene's [grid] "
                        "preset, else standard)")
    p.add_argument("--points", type=int, default=None,
                   help="points of the coarser final grid (at least 12; the finer grid keeps "
                        "the preset's ratio)")
    p.add_argument("--overwrite", action="store_true",
                   help="write a result with status 1 over an existing output file (otherwise "
                        "it goes to <stem>.status1.nc beside it)")
    p.add_argument("--allow-large", action="store_true",
                   help="run even when the estimated memory or time exceeds the limits")


def main(args) -> int:
    from ..api import solve
    from ..errors import SolverError
    from .common import scene_from_args

    out = check_output(args.output)
    scene = scene_from_args(args)
    show = progress_enabled(args)
    try:
        ds = solve(scene, method="grid", preset=args.preset, points=args.points, progress=show,
                   allow_large=args.allow_large)
    except (SolverError, ValueError) as exc:
        raise UserError(str(exc)) from None
    if show:
        sys.stderr.write("\n")
    from ..report import grid_report, summary
    print(grid_report(ds, scene) if "closure_temperature" in ds.attrs else summary(ds))
    status = int(ds["status"])
    write_result(ds, out, args.overwrite)
    return EXIT_OK if status == 0 else EXIT_NOT_CONVERGED
