"""The order of a sweep's tasks: a fixed continuation tree over the points, fed to an engine.

Continuation (:mod:`.continuation`) applies to methods that take a ``start`` (the grid solver).
For those, every point has a *parent*, a neighbouring point it starts from, fixed before the
sweep runs (so the numbers do not depend on the engine, the worker count or the timing):

* the root (solved cold) is the point nearest the centre of the index grid, the lowest index
  among ties, so that the lines grow outwards both ways; not the elastic end of a restitution
  axis: its Maxwellian tail is far too thin a start for inelastic neighbours;
* product mode: the *long* axis (most values; the last of equals) is walked last: a point off
  the root's index on the long axis steps one index toward it along the long axis, any other
  point steps toward the root along its first differing axis.  So the root's line across the
  other axes is solved first and every line along the long axis grows from it;
* list mode: the points form one line, the parent is the neighbour toward the root.

A point whose parent and grandparent lie on one line with it (same axis, numeric values) starts
from their linear extrapolation (secant predictor); otherwise from the parent alone.  If the
parent has no usable solution (failed, lost), the nearest ancestor that has one is used, else the
point starts cold.  Tasks of other methods (closure, DSMC) are independent and fill idle workers.

The engine protocol (:mod:`kinetic.engines`): ``take(n)`` returns up to ``n`` tasks ready to
run (deepest continuation subtrees first, then independent tasks), ``done(task, summary, error)``
records a result, ``remaining`` counts tasks not yet handed out or not finished.
"""
from __future__ import annotations

import json

import numpy as np

from .continuation import accepts_start

__all__ = ["Schedule", "parents"]


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _root(sw) -> int:
    """The point nearest the centre of the index grid (lowest index among ties): chains then
    run outwards both ways.  (Not the elastic end: its Maxwellian tail is far too thin a start
    for inelastic neighbours, the slow front of the grid solver's initial guess.)"""
    shape = sw.shape
    centre = np.array([(n - 1) / 2.0 for n in shape])
    dist = [float(np.abs(np.array(np.unravel_index(i, shape)) - centre).sum())
            for i in range(sw.n_points)]
    return int(np.argmin(dist))


def parents(sw) -> tuple[int, dict]:
    """The root index and ``{point: parent}`` of the continuation tree of sweep ``sw``."""
    shape = sw.shape
    root = _root(sw)
    r = np.unravel_index(root, shape)
    long_axis = max(range(len(shape)), key=lambda k: (shape[k], k))
    par = {}
    for i in range(sw.n_points):
        if i == root:
            continue
        p = list(np.unravel_index(i, shape))
        axes = [long_axis] + [k for k in range(len(shape)) if k != long_axis]
        if len(shape) == 1 or p[long_axis] == r[long_axis]:
            axes = [k for k in range(len(shape)) if k != long_axis] + [long_axis]
        for k in axes:
            if p[k] != r[k]:
                p[k] += 1 if r[k] > p[k] else -1
                break
        par[i] = int(np.ravel_multi_index(p, shape))
    return root, par


def _secant_step(sw, i, q, g):
    """(x_i - x_q) / (x_q - x_g) when i, q, g lie on one numeric axis line, else None."""
    if sw.mode == "list":
        return None
    shape = sw.shape
    a, b, c = (np.array(np.unravel_index(k, shape)) for k in (i, q, g))
    d1, d2 = a - b, b - c
    moving = np.nonzero(d1)[0]
    if len(moving) != 1 or np.count_nonzero(d2) != 1 or d2[moving[0]] == 0:
        return None
    k = int(moving[0])
    vals = sw.axes[k].values
    if not _numeric(vals):
        return None
    x, x1, x2 = float(vals[a[k]]), float(vals[b[k]]), float(vals[c[k]])
    if (x - x1) * (x1 - x2) <= 0 or x1 == x2:
        return None
    return (x - x1) / (x1 - x2)


def _state_from_file(task):
    """The continuation state of a task finished in an earlier run (None if unreadable)."""
    from ..dataset import open_dataset
    from ..scene import Scene
    from .continuation import state_of
    try:
        scene = Scene.from_dict(json.loads(task["scene"]), name=task.get("name", "point"))
        return state_of(open_dataset(task["path"]), scene)
    except (OSError, ValueError, KeyError):
        return None


class Schedule:
    """Hands out the tasks of a sweep in continuation order (module docstring).

    ``tasks``: the task dicts still to compute; ``all_tasks``: every task of the sweep (finished
    ones included: their point files are read for their solutions when a child needs them);
    ``continuation``: False hands every task out at once (cold starts, any order)."""

    def __init__(self, sw, tasks, all_tasks=None, continuation: bool = True):
        self.sw = sw
        self.continuation = continuation
        self.by_key = {(t["index"], t["method"]): t for t in (all_tasks or tasks)}
        todo = {(t["index"], t["method"]) for t in tasks}
        self.todo = todo
        self.free: list = []          # independent tasks, in order
        self.waiting: dict = {}       # method -> set of indices waiting for their parent
        self.states: dict = {}        # (index, method) -> state or None (known)
        self.finished: set = {k for k in self.by_key if k not in todo}
        self.out = 0
        cont_methods = [m for m in sw.methods if continuation and accepts_start(m)]
        self.used_continuation = bool(cont_methods)
        if cont_methods:
            self.root, self.parent = parents(sw)
            self.depth = self._heights()
        tasks = [dict(t, return_dataset=True) for t in tasks]
        for t in tasks:
            if t["method"] in cont_methods:
                self.waiting.setdefault(t["method"], set()).add(t["index"])
            else:
                self.free.append(t)
        self._remaining = len(tasks)

    # -- tree helpers
    def _heights(self) -> dict:
        children: dict = {}
        for i, p in self.parent.items():
            children.setdefault(p, []).append(i)
        height: dict = {}

        def h(i):
            stack = [(i, False)]
            while stack:
                k, seen = stack.pop()
                if k in height:
                    continue
                kids = children.get(k, [])
                if seen or not kids:
                    height[k] = 1 + max((height[c] for c in kids), default=0)
                else:
                    stack.append((k, True))
                    stack.extend((c, False) for c in kids)
            return height[i]

        for i in range(self.sw.n_points):
            h(i)
        return height

    def _state(self, i, method):
        key = (i, method)
        if key not in self.states:
            self.states[key] = None
            t = self.by_key.get(key)
            if t is not None and key in self.finished:
                self.states[key] = _state_from_file(t)
        return self.states[key]

    def _start(self, i, method):
        """States (and secant step) to start point ``i`` from: nearest ancestor with a state."""
        q = self.parent.get(i)
        while q is not None:
            sq = self._state(q, method)
            if sq is not None:
                g = self.parent.get(q)
                if g is not None and self._state(g, method) is not None:
                    step = _secant_step(self.sw, i, q, g)
                    if step is not None:
                        return [sq, self._state(g, method)], step, \
                            f"point {q}, extrapolated from {q} and {g}"
                return [sq], None, f"point {q}"
            q = self.parent.get(q)
        return [], None, "cold (closure)"

    def _ready(self, method) -> list:
        out = []
        for i in self.waiting.get(method, ()):
            q = self.parent.get(i)
            if q is None or (q, method) in self.finished or (q, method) not in self.by_key:
                out.append(i)
        return sorted(out, key=lambda i: (-self.depth.get(i, 0), i))

    # -- engine protocol
    @property
    def remaining(self) -> int:
        return self._remaining

    def take(self, n: int) -> list:
        """Up to ``n`` tasks that may start now."""
        out = []
        for m in list(self.waiting):
            for i in self._ready(m):
                if len(out) >= n:
                    break
                self.waiting[m].discard(i)
                states, step, text = self._start(i, m)
                t = self.by_key[(i, m)]
                t = dict(t, continuation=True, return_dataset=True,
                         attrs=dict(t["attrs"], sweep_start=text))
                if states:
                    t.update(start_states=states, start_step=step)
                out.append(t)
        while len(out) < n and self.free:
            out.append(self.free.pop(0))
        self.out += len(out)
        return out

    def done(self, task, summary, error) -> None:
        """Record a finished (or lost) task; its solution becomes its children's start."""
        key = (task["index"], task["method"])
        self.finished.add(key)
        self.states[key] = (summary or {}).get("state") if error is None else None
        self._remaining -= 1
