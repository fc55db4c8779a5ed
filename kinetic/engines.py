"""Executors: run many sweep tasks on an engine (serial, process pool, Dask).

* :func:`run_task` -- the unit of work of a sweep: :func:`kinetic.api.solve_or_fail` (a failure
  comes back as a dataset with status failed, so the sweep goes on), then write the point file atomically
  (``kinetic.dataset.write_dataset``), return a small summary dict.  It runs inside workers, so it
  takes only plain data (the scene as JSON) and sets numba's thread count first.
* Engines: :class:`SerialEngine`, :class:`PoolEngine` (``concurrent.futures`` with the *spawn*
  context -- numba's OpenMP pool is not fork-safe), :class:`DaskEngine` (``dask.distributed``:
  a scheduler address or a ``LocalCluster``).  ``engine.run(fn, tasks)`` yields
  ``(task, summary_or_None, error_text_or_None)`` as tasks finish, in completion order.
  ``tasks`` is a list or a *feed* (:class:`kinetic.sweep.schedule.Schedule`: ``take(n)`` hands
  out tasks as they become ready, ``done(task, summary, error)`` is told every result,
  ``remaining`` counts the rest); engines keep at most one task per worker in flight, so a task
  released late (a continuation waiting for its neighbour) is not queued behind others.

Workers die with their parent: a pool worker asks the kernel for SIGKILL when its parent
exits (``prctl(PR_SET_PDEATHSIG)``, Linux) and also watches ``os.getppid()`` from a daemon
thread (any POSIX system), so killing the main process of a sweep leaves no worker computing.

Threads: every task calls ``numba.set_num_threads(threads)`` with ``workers * threads <= cores``.
Results do not depend on the thread count (the grid solver's kernels and the DSMC's per-chunk
generators are thread-count independent), so engines give identical numbers.
"""
from __future__ import annotations

import json
import os
import time
import traceback

__all__ = ["run_task", "cpu_count", "SerialEngine", "PoolEngine",
           "DaskEngine", "make_engine", "ListFeed"]


def cpu_count() -> int:
    """Cores this process may use (scheduler affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def _set_threads(threads) -> None:
    if not threads:
        return
    try:
        import numba
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    except ImportError:  # pragma: no cover
        pass


class ListFeed:
    """A fixed list of independent tasks in the feed protocol (module docstring)."""

    def __init__(self, tasks):
        self._tasks = list(tasks)
        self.remaining = len(self._tasks)

    def take(self, n: int) -> list:
        out, self._tasks = self._tasks[:n], self._tasks[n:]
        return out

    def done(self, task, summary, error) -> None:
        self.remaining -= 1


def _feed(tasks):
    return tasks if hasattr(tasks, "take") else ListFeed(tasks)


def _solve_task(task, scene):
    """The dataset of one task: the method run by :func:`kinetic.api.solve_or_fail`, from a
    start built from the neighbours' states when the task carries them (continuation)."""
    from .api import solve_or_fail

    def solve(start):
        return solve_or_fail(scene, task["method"], preset=task.get("preset"),
                             seed=task.get("seed"), particles=task.get("particles"),
                             time=task.get("time"), progress=False, start=start)

    start = None
    if task.get("start_states"):
        from .sweep.continuation import start_from
        start = start_from(scene, task["start_states"], task.get("start_step"))
    ds = solve(start)
    if start is not None and int(ds["status"].values) == 2:
        ds = solve(None)   # the start did not serve: a cold start decides
    return ds


def run_task(task: dict) -> dict:
    """Compute one sweep task and write its point file atomically; return a summary dict.

    task keys: ``scene`` (JSON), ``method``, ``preset``, ``seed``, ``particles``, ``time``,
    ``threads``, ``path`` (point file), ``attrs`` (extra global attributes, str/int/float).
    Continuation: ``start_states`` and ``start_step`` (neighbours' solutions, see
    :mod:`kinetic.sweep.continuation`) give the start; with ``continuation`` the summary
    carries this point's own ``state`` for its neighbours; with ``return_dataset`` the dataset
    itself (so that the sweep assembles without reading the point file back).
    Any exception inside the computation is recorded in the point file as a failure (status 2,
    message with the exception) -- the sweep goes on.  Returns {index, method, status, message,
    wall_time, path} (and ``state``, ``dataset``).
    """
    import numpy as np

    from .api import failed_dataset
    from .dataset import STATUS_FAILED, write_dataset
    from .scene import Scene

    _set_threads(task.get("threads"))
    t0 = time.perf_counter()
    scene = Scene.from_dict(json.loads(task["scene"]), name=task.get("name", "point"))
    try:
        ds = _solve_task(task, scene)
    except Exception as exc:  # noqa: BLE001 - a failed point must not stop the sweep
        tb = traceback.format_exc(limit=3).strip().splitlines()
        ds = failed_dataset(scene, task["method"],
                            f"{task['method']}: {type(exc).__name__}: {exc} ({tb[-1] if tb else ''})",
                            time.perf_counter() - t0)
    ds.attrs.update(task.get("attrs", {}))
    write_dataset(ds, task["path"])
    status = int(ds["status"].values) if "status" in ds else STATUS_FAILED
    wall = float(ds["wall_time"].values) if "wall_time" in ds else float("nan")
    out = {"index": task["index"], "method": task["method"], "status": status,
           "message": ds.attrs.get("message", ""), "wall_time": wall if np.isfinite(wall) else
           time.perf_counter() - t0, "path": task["path"]}
    if task.get("continuation"):
        from .sweep.continuation import state_of
        out["state"] = state_of(ds, scene)
    if task.get("return_dataset"):
        out["dataset"] = ds
    return out


# ----------------------------------------------------------------------------------- engines
class SerialEngine:
    """Run tasks one after the other in this process (``threads`` numba threads each)."""

    name = "serial"

    def __init__(self, threads: int | None = None):
        self.workers = 1
        self.threads = threads or cpu_count()

    def describe(self) -> str:
        return f"serial ({self.threads} numba thread{'s' * (self.threads != 1)})"

    def run(self, fn, tasks):
        feed = _feed(tasks)
        while True:
            batch = feed.take(1)
            if not batch:
                return
            t = dict(batch[0], threads=self.threads)
            try:
                res, err = fn(t), None
            except KeyboardInterrupt:
                raise
            except Exception as exc:  # noqa: BLE001
                res, err = None, f"{type(exc).__name__}: {exc}"
            feed.done(t, res, err)
            yield t, res, err

    def close(self):
        pass


def _die_with_parent(poll: float = 0.5) -> None:  # pragma: no cover - runs in the child
    """Exit when the parent process exits: SIGKILL from the kernel (Linux PR_SET_PDEATHSIG)
    and a daemon thread polling ``os.getppid()`` (portable fallback)."""
    import signal
    import threading

    parent = os.getppid()
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:   # the parent died before the request took effect
        os._exit(1)

    def watch():
        while True:
            time.sleep(poll)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _worker_init(threads: int) -> None:  # pragma: no cover - runs in the child
    _die_with_parent()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    _set_threads(threads)


class PoolEngine:
    """Local process pool (``multiprocessing`` spawn context), ``workers x threads <= cores``."""

    name = "pool"

    def __init__(self, workers: int | None = None, threads: int | None = None):
        cores = cpu_count()
        self.workers = max(1, int(workers or cores))
        self.threads = max(1, int(threads or max(1, cores // self.workers)))

    def describe(self) -> str:
        return (f"process pool ({self.workers} worker{'s' * (self.workers != 1)} x "
                f"{self.threads} numba thread{'s' * (self.threads != 1)}, spawn)")

    def run(self, fn, tasks):
        import multiprocessing as mp
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

        feed = _feed(tasks)
        if not feed.remaining:
            return
        ex = ProcessPoolExecutor(max_workers=min(self.workers, feed.remaining),
                                 mp_context=mp.get_context("spawn"),
                                 initializer=_worker_init, initargs=(self.threads,))
        running: dict = {}
        try:
            while True:
                for t in feed.take(self.workers - len(running)):
                    t = dict(t, threads=self.threads)
                    running[ex.submit(fn, t)] = t
                if not running:
                    return
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    t = running.pop(fut)
                    try:
                        res, err = fut.result(), None
                    except Exception as exc:  # noqa: BLE001 - e.g. BrokenProcessPool
                        res, err = None, f"{type(exc).__name__}: {exc}"
                    feed.done(t, res, err)
                    yield t, res, err
        finally:
            ex.shutdown(wait=True, cancel_futures=True)

    def close(self):
        pass


class DaskEngine:
    """``dask.distributed``: connect to ``address`` (``tcp://host:8786``) or start a
    ``LocalCluster`` of ``local_workers`` workers (one task thread each; ``processes=False``
    runs the workers as threads of this process).  Numba threads per task are chosen per
    host so that tasks x threads <= that host's cores."""

    name = "dask"

    def __init__(self, address: str | None = None, local_workers: int | None = None,
                 processes: bool = True, threads: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover
            raise RuntimeError("the dask engine needs dask.distributed: "
                               "pip install 'dask[distributed]'") from exc
        self._cluster = None
        if address:
            self.client = Client(address)
        else:
            n = max(1, int(local_workers or cpu_count()))
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                         dashboard_address=None)
            self.client = Client(self._cluster)
        self._threads_fixed = threads
        self._plan_threads()

    def _plan_threads(self):
        info = self.client.scheduler_info()["workers"]
        slots_per_host: dict[str, int] = {}
        for w in info.values():
            slots_per_host[w["host"]] = slots_per_host.get(w["host"], 0) + int(w["nthreads"])
        cores = self.client.run(cpu_count)
        self.threads_by_worker = {}
        for addr, w in info.items():
            c = int(cores.get(addr, 1))
            self.threads_by_worker[addr] = self._threads_fixed or max(
                1, c // max(1, slots_per_host[w["host"]]))
        self.workers = sum(int(w["nthreads"]) for w in info.values())
        self.threads = min(self.threads_by_worker.values()) if self.threads_by_worker else 1

    def describe(self) -> str:
        where = "LocalCluster" if self._cluster is not None else self.client.scheduler.address
        return f"dask ({where}, {self.workers} task slots x {self.threads} numba thread(s))"

    def run(self, fn, tasks):
        from distributed import wait

        feed = _feed(tasks)
        running: dict = {}
        try:
            while True:
                for t in feed.take(max(1, self.workers) - len(running)):
                    fut = self.client.submit(_dask_task, fn, dict(
                        t, threads_by_worker=self.threads_by_worker), pure=False)
                    running[fut] = t
                if not running:
                    return
                finished = wait(list(running), return_when="FIRST_COMPLETED").done
                for fut in finished:
                    t = running.pop(fut)
                    try:
                        res, err = fut.result(), None
                    except Exception as exc:  # noqa: BLE001
                        res, err = None, f"{type(exc).__name__}: {exc}"
                    feed.done(t, res, err)
                    yield t, res, err
        finally:
            for f in running:
                f.cancel()

    def close(self):
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def _dask_task(fn, task):  # pragma: no cover - runs on a Dask worker
    from distributed import get_worker

    threads = task.pop("threads_by_worker", {}).get(get_worker().address, 1)
    return fn(dict(task, threads=threads))


def make_engine(kind: str = "pool", workers: int | None = None, threads: int | None = None,
                scheduler: str | None = None, dask_local: int | None = None,
                dask_processes: bool = True):
    """Engine from CLI-style options: kind "serial", "pool" or "dask" (implied by
    ``scheduler`` or ``dask_local``)."""
    if scheduler or dask_local:
        return DaskEngine(address=scheduler, local_workers=dask_local or workers,
                          processes=dask_processes, threads=threads)
    if kind == "serial":
        return SerialEngine(threads)
    if kind == "pool":
        return PoolEngine(workers, threads)
    if kind == "dask":
        return DaskEngine(local_workers=workers, processes=dask_processes, threads=threads)
    raise ValueError(f"engine = {kind!r}: allowed are serial, pool, dask")
