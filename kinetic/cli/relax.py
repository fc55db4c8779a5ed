"""``kinetic relax``: relaxation in time of a homogeneous scene from its ``[initial]`` state."""
from __future__ import annotations


from .common import (EXIT_NOT_CONVERGED, EXIT_OK, UserError, check_output, progress_enabled,
                     write_result)

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    p.add_argument("--time", "-t", type=float, required=True,
                   help="end of the run, reduced time units (> 0)")
    p.add_argument("--preset", default=None, help="accuracy preset of the relaxation "
                   "(default: the scene's [grid] preset, else standard)")
    p.add_argument("--outputs", type=int, default=None,
                   help="number of equally spaced output times (default 101)")
    p.add_argument("--overwrite", action="store_true",
                   help="write a result with status 1 over an existing output file")


def main(args) -> int:
    from ..api import solve
    from ..errors import SolverError
    from .common import scene_from_args

    out = check_output(args.output)
    if not (args.time > 0 and args.time < float("inf")):
        raise UserError(f"--time = {args.time!r}: must be a positive finite number")
    if args.outputs is not None and not 2 <= args.outputs <= 100_000:
        raise UserError(f"--outputs = {args.outputs}: allowed range 2 to 100000")
    scene = scene_from_args(args)
    times = None
    if args.outputs is not None:
        import numpy as np
        times = np.linspace(0.0, args.time, args.outputs)
    try:
        ds = solve(scene, method="relax", time=args.time, output_times=times,
                   preset=args.preset, progress=progress_enabled(args))
    except (SolverError, ValueError) as exc:
        raise UserError(str(exc)) from None
    from ..report import summary
    print(summary(ds))
    status = int(ds["status"])
    write_result(ds, out, args.overwrite)
    return EXIT_OK if status == 0 else EXIT_NOT_CONVERGED
