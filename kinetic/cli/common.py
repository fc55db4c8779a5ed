"""What every command shares: the user-error type, scene arguments, output paths checked before
any work, and the exit statuses.

Exit statuses: 0 ok; 1 finished but not converged, failed its own checks, or interrupted;
2 bad input (one line ``error: ...`` on stderr, no traceback, nothing computed).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["UserError", "EXIT_OK", "EXIT_NOT_CONVERGED", "EXIT_BAD_INPUT", "EXIT_HELP",
           "add_scene_args", "scene_from_args", "check_output", "add_progress_arg",
           "progress_enabled", "write_result"]

EXIT_OK, EXIT_NOT_CONVERGED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_HELP = """exit status: 0 ok; 1 finished but not converged, failed its own checks, or
interrupted (what was computed is written); 2 bad input (nothing computed)."""


class UserError(Exception):
    """An error caused by the user's input; reported as one line, exit status 2."""


def add_scene_args(p: argparse.ArgumentParser) -> None:
    """The scene argument and ``--set`` overrides."""
    from ..scene.files import DEFAULT_SCENE
    p.add_argument("scene", nargs="?", default=None,
                   help=f"scene TOML file or built-in name (default: {DEFAULT_SCENE}; "
                        "see `kinetic scenes`)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scene field, e.g. --set collisions.restitution=0.8 "
                        "--set species[1].mass=2 (repeatable)")


def scene_from_args(args):
    """Load ``args.scene`` (path or built-in name) and apply the ``--set`` overrides."""
    from ..scene import apply_overrides, load_scene
    return apply_overrides(load_scene(getattr(args, "scene", None)),
                           getattr(args, "overrides", None))


def add_progress_arg(p: argparse.ArgumentParser) -> None:
    """``--no-progress`` (every command that shows progress; ``--quiet`` is an alias)."""
    p.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true",
                   help="no progress display on stderr (it is shown only on a terminal)")


def progress_enabled(args) -> bool:
    """Progress on stderr: only on a terminal and without ``--no-progress``."""
    import sys
    return not getattr(args, "no_progress", False) and sys.stderr.isatty()


def check_output(path, what: str = "-o/--output") -> Path | None:
    """Check an output path before any work (:func:`kinetic.output_policy.check_output_path`:
    writable folder, not a folder itself, parent not a file, ``.nc``).  Returns the path (None
    when not given); a bad path is a :class:`UserError`."""
    if path is None:
        return None
    from ..output_policy import OutputPathError, check_output_path
    try:
        return check_output_path(path, what)
    except OutputPathError as exc:
        raise UserError(str(exc)) from None


def write_result(ds, out: Path | None, overwrite: bool = False) -> None:
    """Write a result where the output policy puts it (a status-1 result never replaces an
    existing file unless ``overwrite``), and say where."""
    if out is None:
        return
    import sys

    from ..dataset import write_dataset
    from ..output_policy import place_result
    target, note = place_result(out, int(ds["status"]), overwrite)
    if note:
        print(f"note: {note}", file=sys.stderr)
    write_dataset(ds, target)
    print(f"wrote {target}")


def block_dask() -> bool:
    """Make ``import dask`` fail for this command if dask is installed but not yet imported:
    xarray imports an installed dask when it first checks whether an array is a dask array,
    1.3 s of a ``kinetic run --preset quick`` (measured where the test extras are installed);
    these commands hold numpy arrays only (``kinetic sweep`` keeps dask for its engine;
    ``dsmc-check run`` blocks it too).
    Returns whether it blocked."""
    if "dask" in sys.modules:
        return False
    sys.modules["dask"] = None     # the import system's "not importable" marker
    _forget_dask_probe()
    return True


def _forget_dask_probe() -> None:
    """Clear xarray's cached answer to "is dask installed?" (``module_available`` is an
    ``lru_cache``), if xarray is imported: a True cached before :func:`block_dask` would make
    xarray import ``dask.base`` past the block (seen when a command runs in a process that used
    xarray before, e.g. a test)."""
    utils = sys.modules.get("xarray.namedarray.utils")
    probe = getattr(utils, "module_available", None)
    if hasattr(probe, "cache_clear"):
        probe.cache_clear()


def unblock_dask() -> None:
    """Undo :func:`block_dask` (a caller in the same process may use dask later), including
    xarray's record that dask was not importable."""
    if sys.modules.get("dask", 0) is None:
        del sys.modules["dask"]
    _forget_dask_probe()
    pycompat = sys.modules.get("xarray.namedarray.pycompat")
    cache = getattr(pycompat, "_cached_duck_array_modules", None)
    if isinstance(cache, dict):
        cache.pop("dask", None)
