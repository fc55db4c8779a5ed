"""``kinetic relax``: relaxation in time of a homogeneous scene from its ``[initial]`` state
(radial grids; an anisotropic scene in d = 2 on Cartesian grids, kinetic.methods.relax_run)."""
from __future__ import annotations

from .common import (EXIT_NOT_CONVERGED, EXIT_OK, UserError, check_output, progress_enabled,
                     write_result)

__all__ = ["add_arguments", "axis_line", "main", "series_line"]


def add_arguments(p) -> None:
    p.add_argument("--time", "-t", type=float, required=True,
                   help="end of the run, reduced time units (> 0)")
    p.add_argument("--preset", default=None, help="accuracy preset of the relaxation "
                   "(default: the scene's [grid] preset, else standard; anisotropic scenes: "
                   "the Cartesian presets that work, default quick)")
    p.add_argument("--outputs", type=int, default=None,
                   help="number of equally spaced output times (default 101)")
    p.add_argument("--no-error-bars", action="store_true",
                   help="skip the companion relaxation on a coarser grid that gives the time "
                        "series their error bars (about 0.3-0.4 of the run's cost; Cartesian "
                        "grids: about 0.4-0.65)")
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
    if scene.anisotropic:                 # the preset checked before any work
        from ..methods.relax_run import anisotropic_preset
        try:
            anisotropic_preset(scene, args.preset)
        except SolverError as exc:
            raise UserError(str(exc)) from None
    times = None
    if args.outputs is not None:
        import numpy as np
        times = np.linspace(0.0, args.time, args.outputs)
    try:
        ds = solve(scene, method="relax", time=args.time, output_times=times,
                   preset=args.preset, progress=progress_enabled(args),
                   errors=not args.no_error_bars)
    except (SolverError, ValueError) as exc:
        raise UserError(str(exc)) from None
    from ..report import summary
    print(summary(ds))
    for line in (series_line(ds), axis_line(ds)):
        if line:
            print(line)
    status = int(ds["status"])
    write_result(ds, out, args.overwrite)
    return EXIT_OK if status == 0 else EXIT_NOT_CONVERGED


def series_line(ds) -> str:
    """T_i at the last output time with its error bar and the largest relative bar of T_i(t)
    (kinetic.relax_error); empty without the error variables."""
    if "temperature_t_error" not in ds:
        return ""
    import numpy as np
    T, e = ds["temperature_t"].values, ds["temperature_t_error"].values
    if not np.all(np.isfinite(e)):
        return f"T_i(t): no error estimate ({ds['temperature_t_error'].attrs.get('comment', '')})"
    rel = e / np.abs(T)
    k = int(np.argmax(rel.max(axis=1)))
    last = ", ".join(f"{x:.6g} ± {y:.1g}" for x, y in zip(T[-1], e[-1]))
    return (f"T_i(t = {float(ds.t[-1]):g}) = {last}; largest relative error bar of T_i(t) "
            f"{rel[k].max():.1e} at t = {float(ds.t[k]):g}")


def axis_line(ds) -> str:
    """T_i,k at the last output time of an anisotropic (Cartesian) relaxation, with their error
    bars where estimated (kinetic.anisotropic_relax_error); empty for others."""
    if "temperature_axis_t" not in ds or ds.sizes.get("t", 0) == 0:
        return ""
    import numpy as np
    Tk = ds["temperature_axis_t"].values[-1]
    head = f"T_i,k (x, y) at t = {float(ds.t[-1]):g}: "
    err = ds.get("temperature_axis_t_error")
    if err is not None and np.all(np.isfinite(err.values[-1])):
        e = err.values[-1]
        return head + ", ".join(f"({x:.6g} ± {ex:.1g}, {y:.6g} ± {ey:.1g})"
                                for (x, y), (ex, ey) in zip(Tk, e))
    why = ("skipped (--no-error-bars)" if err is None
           else err.attrs.get("comment", "not estimated"))
    return head + ", ".join(f"({x:.6g}, {y:.6g})" for x, y in Tk) + f"; no error bars ({why})"
