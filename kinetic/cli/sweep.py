"""``kinetic sweep``: run or resume a parameter sweep on an engine (pool, serial, Dask)."""
from __future__ import annotations

import sys
from pathlib import Path

from .common import (EXIT_NOT_CONVERGED, EXIT_OK, UserError, add_progress_arg, check_output)

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    """Options of ``kinetic sweep`` (the sweep file and -o come from the parser)."""
    p.add_argument("--engine", choices=("pool", "serial", "dask"), default="pool",
                   help="where tasks run (default: local process pool, spawn context)")
    p.add_argument("--workers", "-j", type=int, default=None,
                   help="worker processes (default: all cores)")
    p.add_argument("--threads", type=int, default=None,
                   help="numba threads per task (default: cores // workers)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask.distributed scheduler, e.g. tcp://host:8786 (implies --engine dask)")
    p.add_argument("--dask-local", type=int, default=None, metavar="N",
                   help="start a dask LocalCluster with N workers (implies --engine dask)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="change the base scene, e.g. --set bath.rate=0.2 (repeatable)")
    p.add_argument("--retry-failed", action="store_true", help="recompute failed tasks")
    p.add_argument("--no-continuation", action="store_true",
                   help="start every grid point cold (default: from a neighbour's solution)")
    p.add_argument("--max-points", type=int, default=None, metavar="N",
                   help="allow sweeps of up to N points (default 10000)")
    add_progress_arg(p)
    p.add_argument("--list", action="store_true", help="list the built-in sweeps and exit")


def main(args) -> int:
    """``kinetic sweep SWEEP.toml [-o OUT.nc]``: run or resume a sweep, print the summary."""
    from ..engines import make_engine
    from ..scene import parse_overrides
    from ..sweep import builtin_sweeps, load_sweep, run_sweep, work_folder

    if getattr(args, "list", False):
        for k, v in builtin_sweeps().items():
            print(f"{k}  {' '.join(str(v).split())}")
        return EXIT_OK
    if args.sweep is None:
        raise UserError("sweep: give a sweep TOML file or a built-in sweep name "
                        f"({', '.join(builtin_sweeps())}); `kinetic sweep --list` lists them")
    for opt in ("workers", "threads", "dask_local", "max_points"):
        v = getattr(args, opt)
        if v is not None and v < 1:
            raise UserError(f"--{opt.replace('_', '-')} = {v}: need at least 1")
    sw = load_sweep(args.sweep, parse_overrides(args.overrides), max_points=args.max_points)
    output = args.output or f"{sw.name}.nc"
    if Path(output).is_dir():
        output = str(Path(output) / f"{sw.name}.nc")
    check_output(output)
    try:
        engine = make_engine(args.engine, workers=args.workers, threads=args.threads,
                             scheduler=args.scheduler, dask_local=args.dask_local)
    except (OSError, RuntimeError, ValueError) as exc:
        raise UserError(f"engine: {' '.join(str(exc).split())}") from None
    print(f"sweep {sw.name}: {sw.n_points} points x {len(sw.methods)} method(s) "
          f"({', '.join(sw.methods)}), axes "
          + ", ".join(f"{a.name}[{len(a.values)}]" for a in sw.axes)
          + f"; work folder {work_folder(output)}; engine {engine.describe()}", file=sys.stderr)
    try:
        _, summ = run_sweep(sw, output, engine=engine,
                            progress=False if args.no_progress else None,
                            retry_failed=args.retry_failed,
                            continuation=False if args.no_continuation else None,
                            log=lambda s: print(f"  {s}", file=sys.stderr))
    finally:
        engine.close()
    print(summ)
    return EXIT_OK if summ.failed == 0 else EXIT_NOT_CONVERGED
