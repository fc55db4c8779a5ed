"""Independent replicas of a homogeneous DSMC run, one process per core.

A DSMC estimate's standard error falls as ``1/sqrt(samples)``; R independent copies of the same
N-particle system, each run for the requested time on its own core, give R times the samples in
the same wall time, so a given error bar is reached about R times sooner (the kernels are
serial and share nothing).  Each replica is the full system (N particles: the finite-N bias is
that of one run of N particles, not of N/R), seeded with its own child
``numpy.random.SeedSequence(seed).spawn(R)[r]`` (one replica: ``SeedSequence(seed)`` itself, so a
single-replica run is bit-identical to the plain run).  :mod:`dsmc_check.analysis` pools their
samples and batches and checks their scatter.

A script that calls ``run(..., replicas=R)`` with R > 1 must guard its top level with
``if __name__ == "__main__":`` (``spawn`` imports the main module in every worker).
Processes are started with ``spawn`` (no fork of a parent holding threads or open netCDF files);
each worker dies with its parent (Linux ``PR_SET_PDEATHSIG``).  Ctrl-C: every worker stops at its
next sampling time and returns what it has (the records up to its last complete sample); further
Ctrl-C presses while the results are collected are ignored.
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


def _interrupt_once(signum, frame):
    """First SIGINT in a worker: KeyboardInterrupt (stops the run cleanly); later ones ignored."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def _worker_init():
    try:  # die with the parent (Linux)
        import ctypes
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    signal.signal(signal.SIGINT, _interrupt_once)


def _simulate(args):
    from .sampling import simulate
    system, t_end, dt, seed, t_init, progress, edges = args
    return simulate(system, t_end, dt, seed, t_init, progress=progress, edges=edges)


def run_replicas(system, t_end, dt, seed, t_init, replicas: int, progress: bool):
    """Records of ``replicas`` independent runs (:func:`dsmc_check.homogeneous.simulate`)."""
    from .sampling import histogram_edges, simulate

    if replicas == 1:
        return [simulate(system, t_end, dt, seed, t_init, progress=progress)]
    import concurrent.futures as cf
    import multiprocessing as mp

    seeds = np.random.SeedSequence(seed).spawn(replicas)
    edges = histogram_edges()
    jobs = [(system, t_end, dt, seeds[r], t_init, progress and r == 0, edges)
            for r in range(replicas)]
    ex = cf.ProcessPoolExecutor(max_workers=replicas, mp_context=mp.get_context("spawn"),
                                initializer=_worker_init)
    try:
        futures = [ex.submit(_simulate, j) for j in jobs]
        try:
            cf.wait(futures)
        except KeyboardInterrupt:
            # stop the workers at their next sampling time (they may not have seen the signal
            # if it was sent to this process only), then collect what they computed
            old = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                for p in list(getattr(ex, "_processes", {}).values()):
                    try:
                        os.kill(p.pid, signal.SIGINT)
                    except OSError:
                        pass
                cf.wait(futures)
            finally:
                signal.signal(signal.SIGINT, old)
        recs = [f.result() for f in futures]
    finally:
        ex.shutdown(wait=True, cancel_futures=True)
    if progress:
        sys.stderr.flush()
    return recs
