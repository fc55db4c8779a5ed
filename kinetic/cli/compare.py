"""``kinetic compare``: closure, grid solver and DSMC (any registered methods) side by side."""
from __future__ import annotations

import sys

import numpy as np

from ..grid.presets import PRESETS
from ..methods import names
from .common import (EXIT_NOT_CONVERGED, EXIT_OK, UserError, add_progress_arg, check_output,
                     progress_enabled, scene_from_args)

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    """Options of ``kinetic compare`` (scene, -o, --set come from the parser)."""
    p.add_argument("--preset", default=None, choices=tuple(PRESETS),
                   help=f"grid accuracy preset: {', '.join(PRESETS)} (default: the scene's "
                        "[grid] preset, else standard)")
    p.add_argument("--particles", "-n", type=int, default=None,
                   help="DSMC particle number (default: scene's [dsmc] or the DSMC default)")
    p.add_argument("--time", "-t", type=float, default=None,
                   help="DSMC simulated time in reduced units (default: the DSMC default)")
    p.add_argument("--seed", "-s", type=int, default=None, help="DSMC seed")
    p.add_argument("--methods", default=None,
                   help=f"comma-separated subset of {','.join(names())} (default: "
                        f"{','.join(names(compare_only=True))})")
    add_progress_arg(p)


def main(args) -> int:
    """``kinetic compare SCENE [-o OUT.nc]``: print the table, optionally write the dataset."""
    out = check_output(args.output)
    scene = scene_from_args(args)
    methods = names(compare_only=True) if args.methods is None else \
        [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = [m for m in methods if m not in names()]
    if bad or not methods:
        raise UserError(f"--methods = {args.methods!r}: allowed are {', '.join(names())}")
    if args.particles is not None and args.particles < 2:
        raise UserError(f"--particles = {args.particles}: need at least 2")
    if args.time is not None and not args.time > 0:
        raise UserError(f"--time = {args.time}: must be > 0")
    preset = args.preset or scene.grid.get("preset", "standard")
    if preset not in PRESETS:
        raise UserError(f"grid.preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    quiet = not progress_enabled(args)
    from ..compare import compare, format_table
    from ..dataset import write_dataset

    def progress(m):
        if not quiet:
            print(f"  running {m} ...", file=sys.stderr, flush=True)

    ds = compare(scene, methods, preset=preset, particles=args.particles, time=args.time,
                 seed=args.seed, progress=progress)
    print(format_table(ds))
    if out is not None:
        write_dataset(ds, out)
        print(f"wrote {out}")
    st = ds["status"].values
    return EXIT_OK if np.all(st == 0) else EXIT_NOT_CONVERGED
