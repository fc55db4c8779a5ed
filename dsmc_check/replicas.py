"""Independent replicas of a homogeneous DSMC run, one thread per core.

A DSMC estimate's standard error falls as ``1/sqrt(samples)``; R independent copies of the same
N-particle system, each run for the requested time on its own core, give R times the samples in
the same wall time, so a given error bar is reached about R times sooner (the kernels are
serial and share nothing).  Each replica is the full system (N particles: the finite-N bias is
that of one run of N particles, not of N/R), seeded with its own child
``numpy.random.SeedSequence(seed).spawn(R)[r]`` (one replica: ``SeedSequence(seed)`` itself, so a
single-replica run is bit-identical to the plain run).  :mod:`dsmc_check.analysis` pools their
samples and batches and checks their scatter.

The replicas run in threads of this process (the kernels release the GIL; see
:func:`run_replicas`).  Ctrl-C: every replica stops at its next sampling time and returns what it
has (the records up to its last complete sample); further Ctrl-C presses while the results are
collected are ignored.
"""
from __future__ import annotations

import os
import signal
import sys

import numpy as np

__all__ = ["check_replicas", "run_replicas", "cpu_count"]


def cpu_count() -> int:
    """Cores this process may use (affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def check_replicas(replicas) -> int:
    """Number of replicas: a positive integer, or 0 for one per core; at most 4 per core."""
    try:
        r = int(replicas)
    except (TypeError, ValueError):
        raise ValueError(f"replicas = {replicas!r}: expected an integer >= 0 (0: one per core)"
                         ) from None
    if r != replicas and not isinstance(replicas, (int, np.integer)):
        if float(replicas) != r:
            raise ValueError(f"replicas = {replicas!r}: expected an integer >= 0")
    if r == 0:
        return cpu_count()
    if r < 0:
        raise ValueError(f"replicas = {r}: expected an integer >= 0 (0: one per core)")
    if r > 4 * cpu_count():
        raise ValueError(f"replicas = {r}: at most {4 * cpu_count()} (4 per core on this "
                         f"machine with {cpu_count()} cores); replicas beyond the core count "
                         f"only share the cores")
    return r


def _simulate(system, t_end, dt, seed, t_init, progress, stop):
    from .sampling import simulate
    return simulate(system, t_end, dt, seed, t_init, progress=progress, stop=stop)


def run_replicas(system, t_end, dt, seed, t_init, replicas: int, progress: bool):
    """Records of ``replicas`` independent runs (:func:`dsmc_check.sampling.simulate`), one
    thread each.

    Threads, not processes: the event kernels release the GIL (``nogil``), so R threads use R
    cores with no start-up (a spawned process would import numba, numpy and the cached kernels
    again: about 5 s, which ate the gain of short runs) and no copies of the system.  The Python
    work between kernel calls is a few numpy operations per sampling interval.  Ctrl-C reaches
    the main thread only: it sets a shared stop flag that every replica checks at its next
    sampling time; the records up to each replica's last complete sample are returned.
    """
    from .sampling import simulate

    if replicas == 1:
        return [simulate(system, t_end, dt, seed, t_init, progress=progress)]
    import concurrent.futures as cf
    import threading

    seeds = np.random.SeedSequence(seed).spawn(replicas)
    stop = threading.Event()
    ex = cf.ThreadPoolExecutor(max_workers=replicas, thread_name_prefix="dsmc-replica")
    try:
        futures = [ex.submit(_simulate, system, t_end, dt, seeds[r], t_init,
                             progress and r == 0, stop) for r in range(replicas)]
        try:
            while not all(f.done() for f in futures):
                cf.wait(futures, timeout=0.2)
        except KeyboardInterrupt:
            stop.set()
            old = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                cf.wait(futures)
            finally:
                signal.signal(signal.SIGINT, old)
        recs = [f.result() for f in futures]
    finally:
        stop.set()
        ex.shutdown(wait=True, cancel_futures=True)
    if progress:
        sys.stderr.flush()
    return recs
