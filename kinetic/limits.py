"""Up-front resource limits: estimate the memory and time a computation implies, refuse early.

Every method estimates what it is about to allocate and how long it will run *before* the work
starts (the grid solver from its grid sizes, the DSMC from particles, samples and collisions)
and calls :func:`check`.  A request beyond the limits is refused with one line that gives the
estimate, the limit and how to override it (``--allow-large`` on the command line,
``allow_large=True`` in Python), instead of dying minutes later with ``MemoryError``.

Limits: memory at most :data:`MEMORY_FRACTION` of the memory available now (``MemAvailable`` of
``/proc/meminfo``; the physical memory where that is unknown), time at most
:data:`MAX_SECONDS`.  Both can be changed through the environment variables
``KINETIC_MAX_MEMORY`` (bytes, suffixes K/M/G/T accepted) and ``KINETIC_MAX_SECONDS``.
"""
from __future__ import annotations

import os

__all__ = ["ResourceError", "check", "memory_limit", "time_limit", "format_bytes",
           "format_seconds", "MEMORY_FRACTION", "MAX_SECONDS"]

#: fraction of the currently available memory one computation may plan to use
MEMORY_FRACTION = 0.8
#: default longest planned run time, seconds
MAX_SECONDS = 3600.0


class ResourceError(ValueError):
    """A computation would exceed the memory or time limit (one-line message)."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))


def format_bytes(n: float) -> str:
    """``1536 -> '1.5 KiB'`` (binary prefixes)."""
    n = float(n)
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024.0 or unit == "TiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{n:.0f} B"
        n /= 1024.0
    return f"{n:.3g} TiB"  # pragma: no cover


def format_seconds(s: float) -> str:
    """``5400 -> '1.5 h'``."""
    s = float(s)
    if s < 120:
        return f"{s:.3g} s"
    if s < 7200:
        return f"{s / 60:.3g} min"
    if s < 2 * 86400:
        return f"{s / 3600:.3g} h"
    return f"{s / 86400:.3g} days"


def _parse_bytes(text: str) -> float:
    t = text.strip().upper().rstrip("B").rstrip("I")
    mult = {"K": 2 ** 10, "M": 2 ** 20, "G": 2 ** 30, "T": 2 ** 40}
    if t and t[-1] in mult:
        return float(t[:-1]) * mult[t[-1]]
    return float(t)


def _available_memory() -> float:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 8.0 * 2 ** 30


def memory_limit() -> float:
    """Bytes one computation may plan to allocate (``KINETIC_MAX_MEMORY`` or
    :data:`MEMORY_FRACTION` of the available memory)."""
    env = os.environ.get("KINETIC_MAX_MEMORY")
    if env:
        try:
            return _parse_bytes(env)
        except ValueError:
            raise ResourceError(f"KINETIC_MAX_MEMORY = {env!r}: expected a number of bytes "
                                "such as 4e9 or 4G") from None
    return MEMORY_FRACTION * _available_memory()


def time_limit() -> float:
    """Seconds one computation may plan to run (``KINETIC_MAX_SECONDS`` or :data:`MAX_SECONDS`)."""
    env = os.environ.get("KINETIC_MAX_SECONDS")
    if env:
        try:
            return float(env)
        except ValueError:
            raise ResourceError(f"KINETIC_MAX_SECONDS = {env!r}: expected a number of "
                                "seconds") from None
    return MAX_SECONDS


def check(nbytes: float, seconds: float, what: str, allow: bool = False,
          override: str = "--allow-large") -> None:
    """Refuse a computation whose estimated memory ``nbytes`` or run time ``seconds`` exceeds
    the limits (:func:`memory_limit`, :func:`time_limit`), unless ``allow``.

    ``what`` names the request in the message (e.g. ``"DSMC with 1e9 particles"``);
    ``override`` is how the user lifts the limit.  Raises :class:`ResourceError` (a
    ``ValueError``) with one line: the estimate, the limit, what to change.  Memory beyond the
    *physical* memory is refused even with ``allow`` (it could only end in ``MemoryError``).
    """
    nbytes = float(nbytes)
    seconds = float(seconds)
    if not (nbytes >= 0 and seconds >= 0):
        raise ResourceError(f"{what}: the resource estimate is not a number "
                            f"({nbytes!r} bytes, {seconds!r} s); check the inputs")
    mem = memory_limit()
    physical = _physical_memory()
    if nbytes > physical:
        raise ResourceError(f"{what} needs about {format_bytes(nbytes)} of memory, more than "
                            f"this machine has ({format_bytes(physical)}); reduce the size")
    if allow:
        return
    if nbytes > mem:
        raise ResourceError(f"{what} needs about {format_bytes(nbytes)} of memory (limit "
                            f"{format_bytes(mem)}, {MEMORY_FRACTION:.0%} of the available "
                            f"memory); reduce the size or pass {override} to run it anyway")
    tmax = time_limit()
    if seconds > tmax:
        raise ResourceError(f"{what} would take about {format_seconds(seconds)} (limit "
                            f"{format_seconds(tmax)}); reduce it or pass {override} to run it "
                            "anyway")


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return float("inf")
