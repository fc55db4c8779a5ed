"""Progress displays on stderr, one for every long-running kind of work.

Each is a no-op when disabled; none is shown when stderr is not a terminal unless forced.
"""
from __future__ import annotations

import sys
import time

__all__ = ["newton_printer", "Bar"]


def newton_printer(stream=None):
    """callable(stage, step, residual) printing the Newton progress of a grid solve."""
    stream = stream or sys.stderr

    def show(stage, k, r):
        stream.write(f"\r  {stage}: Newton step {k}, residual {r:.2e}   ")
        stream.flush()
    return show


class Bar:
    """A one-line progress bar: ``update(done, extra)``, ``close()``.

    total: the amount of work (simulated time, points, ...); unit: its name in the line.
    """

    def __init__(self, total: float, enabled: bool, label: str = "", unit: str = "",
                 stream=None, every: float = 0.5):
        self.total, self.enabled, self.label, self.unit = float(total), bool(enabled), label, unit
        self.stream = stream or sys.stderr
        self.every = every
        self.t0 = time.perf_counter()
        self.last = -1.0

    def update(self, done: float, extra: str = "", force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self.last < self.every:
            return
        self.last = now
        frac = min(1.0, done / self.total) if self.total > 0 else 1.0
        el = now - self.t0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r{self.label}[{bar:<30}] {100 * frac:5.1f}% {extra} "
                          f"elapsed {el:.0f} s, left ~{eta:.0f} s   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
