"""Start-up benchmark: wall time of fresh ``kinetic`` processes (medians of repeated runs).

    python tests/benchmarks/startup.py [--repeat 5]

Prints a markdown table: command, median, min, max (seconds).  The numba kernels must already
be in the cache (run ``kinetic run`` once before); set NUMBA_CACHE_DIR as for every command.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

COMMANDS = [
    ("kinetic --help", ["--help"]),
    ("kinetic scenes", ["scenes"]),
    ("kinetic plan", ["plan"]),
    ("bad input (--set alpha=2)", ["run", "--set", "alpha=2"]),
    ("kinetic run --preset quick", ["run", "--preset", "quick"]),
    ("kinetic run", ["run"]),
]


def timed(argv) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "kinetic", *argv], capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    timed(["run", "--preset", "quick"])  # warm the kernel cache and the file cache
    print("| command | median [s] | min [s] | max [s] |\n|---|---|---|---|")
    for name, argv in COMMANDS:
        ts = [timed(argv) for _ in range(a.repeat)]
        print(f"| `{name}` | {statistics.median(ts):.3f} | {min(ts):.3f} | {max(ts):.3f} |",
              flush=True)


if __name__ == "__main__":
    main()
