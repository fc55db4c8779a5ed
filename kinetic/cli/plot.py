"""``kinetic plot``: figures of an output file (PNG)."""
from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, UserError

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    """Options of ``kinetic plot`` (path and -o come from the parser)."""
    p.add_argument("--var", default=None, help="sweeps: variable to plot (default "
                                               "temperature_ratio and a2)")
    p.add_argument("--x", default=None, help="sweeps: axis on the abscissa (default: last axis)")
    p.add_argument("--hue", default=None, help="sweeps: axis giving one curve per value")


def main(args) -> int:
    """``kinetic plot OUT.nc [-o PREFIX|FOLDER]``: write PNG figures, print their paths."""
    from ..plot import plot_file

    if not Path(args.path).is_file():
        raise UserError(f"plot: no such file {args.path!r}")
    try:
        paths = plot_file(args.path, args.output, var=args.var, x=args.x, hue=args.hue)
    except RuntimeError as exc:
        raise UserError(str(exc)) from None
    except (OSError, ValueError, KeyError) as exc:
        raise UserError(f"plot: {args.path}: {' '.join(str(exc).split())}") from None
    for p in paths:
        print(f"wrote {p}")
    return EXIT_OK
