"""Where a result file goes: output paths checked before the work, failed results kept apart.

Two rules shared by every command that writes netCDF (``kinetic run``, ``dsmc-check run``, ...):

* :func:`check_output_path` before any work: the path must end in ``.nc``, must not be a folder,
  its parent must be an existing, writable folder (not a file), and an existing file there must be
  writable.  Otherwise a :class:`OutputPathError` (``ValueError``, one line; exit status 2).
* :func:`place_result` after the work: a result with status 0 goes to the requested path.  A
  result with a non-zero status (not converged, interrupted, failed its own checks) goes there
  only if no file exists yet or ``overwrite`` is set; otherwise it goes next to it as
  ``<stem>.status<k>.nc`` (k the status) and the returned note says where, so a good earlier
  file is never silently replaced by a worse one.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["OutputPathError", "check_output_path", "place_result", "SUFFIX"]

SUFFIX = ".nc"


class OutputPathError(ValueError):
    """An output path that cannot be written (one-line message)."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


def check_output_path(path, option: str = "-o") -> Path:
    """Validate an output path before any work; returns it as a :class:`~pathlib.Path`."""
    p = Path(path)
    if str(path).strip() == "":
        raise OutputPathError(f"{option}: empty output path")
    if p.is_dir():
        raise OutputPathError(f"{option} {path}: is a folder; give a file name ending in "
                              f"{SUFFIX}")
    if p.suffix != SUFFIX:
        raise OutputPathError(f"{option} {path}: the output is netCDF; the file name must end "
                              f"in {SUFFIX}")
    parent = p.parent if str(p.parent) else Path(".")
    # the nearest existing ancestor decides (a missing folder is created by the writer)
    anc = parent
    while not anc.exists():
        if anc.parent == anc:
            break
        anc = anc.parent
    if anc.exists() and not anc.is_dir():
        raise OutputPathError(f"{option} {path}: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK) or not _can_create(anc):
        raise OutputPathError(f"{option} {path}: folder {anc} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputPathError(f"{option} {path}: the existing file is not writable")
    return p


def _can_create(folder: Path) -> bool:
    """Probe: can a file be created in ``folder`` (read-only mounts, pseudo file systems)?"""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".kinetic-write-probe-")
    except OSError:
        return False
    os.close(fd)
    try:
        os.unlink(tmp)
    except OSError:
        pass
    return True


def place_result(path, status: int, overwrite: bool = False) -> tuple[Path, str]:
    """Path where a result of ``status`` is written, and a note for the user ("" if none).

    Status 0, or no file at ``path`` yet, or ``overwrite``: ``path`` itself.  Otherwise
    ``<stem>.status<k>.nc`` beside it (k = status), with a note naming both files.
    """
    p = Path(path)
    status = int(status)
    if status == 0 or overwrite or not p.exists():
        return p, ""
    alt = p.with_name(f"{p.stem}.status{status}{SUFFIX}")
    return alt, (f"status {status}: kept the existing {p} and wrote this result to {alt} "
                 f"(pass --overwrite to replace {p})")
