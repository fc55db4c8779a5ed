"""``dsmc-check``: command line of the homogeneous DSMC (also ``python -m dsmc_check``).

    dsmc-check run [SCENE] [-o OUT.nc] [--particles N] [--time T] [--seed S] [--set PATH=VALUE]

SCENE is a TOML file or a built-in scene name (default: the package's default scene).  Defaults
for N, T, S come from the scene's ``[dsmc]`` table, else from dsmc_check.homogeneous
(DEFAULT_PARTICLES particles, DEFAULT_TIME_MFT mean free times, seed 0).  The summary is printed
to stdout; Ctrl-C stops the run and still writes what was sampled (status not_converged).
User errors print one line ``error: ...`` to stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import sys

from .homogeneous import DEFAULT_PARTICLES, DEFAULT_TIME_MFT


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dsmc-check",
        description="Continuous-time homogeneous DSMC of a driven granular mixture "
                    "(cross-check of the kinetic grid solver).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("run", help="simulate a scene and write the shared netCDF schema")
    p.add_argument("scene", nargs="?", default=None,
                   help="scene TOML file or built-in name (default: the default scene)")
    p.add_argument("-o", "--output", default=None, help="output netCDF file (default: none, "
                                                         "summary only)")
    p.add_argument("--particles", "-n", type=int, default=None,
                   help=f"total number of particles (default [dsmc] particles or "
                        f"{DEFAULT_PARTICLES})")
    p.add_argument("--time", "-t", type=float, default=None,
                   help=f"simulated time in reduced units (default [dsmc] time or "
                        f"{DEFAULT_TIME_MFT:g} mean free times)")
    p.add_argument("--seed", "-s", type=int, default=None, help="random seed (default [dsmc] "
                                                                 "seed or 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="PATH=VALUE", help="override a scene field (repeatable), e.g. "
                                              "--set collisions.restitution=0.8")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", dest="progress", action="store_true", default=None,
                   help="always show the progress bar")
    g.add_argument("--no-progress", dest="progress", action="store_false",
                   help="never show the progress bar")
    return parser


def _error(msg: str) -> int:
    sys.stderr.write(f"error: {' '.join(str(msg).split())}\n")
    return 2


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command != "run":
        parser.print_help()
        return 2 if args.command is None else 0
    from kinetic.scene import SceneError

    try:
        from kinetic.cli.common import scene_from_args
        scene = scene_from_args(args)
        if args.particles is not None and args.particles < 2:
            raise ValueError(f"--particles = {args.particles}: need at least 2")
        if args.time is not None and not args.time > 0:
            raise ValueError(f"--time = {args.time}: must be positive")
        if args.seed is not None and args.seed < 0:
            raise ValueError(f"--seed = {args.seed}: must be a non-negative integer")
        from . import homogeneous
        ds = homogeneous.run(scene, particles=args.particles, time=args.time, seed=args.seed,
                             progress=args.progress)
        from kinetic.dataset import write_dataset
        from kinetic.report import summary
        if args.output:
            write_dataset(ds, args.output)
    except (SceneError, ValueError, OSError) as exc:
        return _error(exc)
    print(summary(ds))
    if args.output:
        print(f"written: {args.output}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
