"""Cell lists: uniform cells per axis, a counting sort that reorders the particle arrays by cell.

Cell ``(i_0, ..., i_{d-1})`` with ``i_k = floor(x_k n_k / L_k)`` has the flat index
``i_0 + n_0 (i_1 + n_1 i_2)``.  :func:`sort_particles` computes every particle's cell, counts them,
and gathers ``x, v, sp, pid`` into cell order (a stable counting sort, O(N + cells)), so that the
particles of cell ``c`` are ``start[c]:start[c+1]`` and contiguous in memory.
"""
from __future__ import annotations

from numba import njit, prange

from .rng import JIT_OPTIONS, PARALLEL_OPTIONS

__all__ = ["cell_of", "sort_particles"]


@njit(**JIT_OPTIONS)
def cell_of(xp, box, nc):
    """Flat cell index of the position ``xp`` (d,)."""
    d = xp.shape[0]
    idx = 0
    mul = 1
    for k in range(d):
        ik = int(xp[k] * nc[k] / box[k])
        if ik >= nc[k]:
            ik = nc[k] - 1
        elif ik < 0:
            ik = 0
        idx += mul * ik
        mul *= nc[k]
    return idx


@njit(**PARALLEL_OPTIONS)
def _cell_ids(x, box, nc, cid):
    for p in prange(x.shape[0]):
        cid[p] = cell_of(x[p], box, nc)


@njit(**JIT_OPTIONS)
def _count(cid, start):
    start[:] = 0
    for p in range(cid.shape[0]):
        start[cid[p] + 1] += 1
    for c in range(start.shape[0] - 1):
        start[c + 1] += start[c]


@njit(**JIT_OPTIONS)
def _order(cid, start, order):
    fill = start[:-1].copy()
    for p in range(cid.shape[0]):
        c = cid[p]
        order[fill[c]] = p
        fill[c] += 1


@njit(**PARALLEL_OPTIONS)
def _gather(order, x, v, sp, pid, x2, v2, sp2, pid2):
    d = x.shape[1]
    for q in prange(order.shape[0]):
        p = order[q]
        for c in range(d):
            x2[q, c] = x[p, c]
            v2[q, c] = v[p, c]
        sp2[q] = sp[p]
        pid2[q] = pid[p]


def sort_particles(x, v, sp, pid, box, nc, cid, start, order, x2, v2, sp2, pid2):
    """Sort by cell: fills ``start`` (ncell + 1,) and writes the reordered arrays into
    ``x2, v2, sp2, pid2`` (the caller swaps the buffers).  ``cid``, ``order`` are (N,) work."""
    _cell_ids(x, box, nc, cid)
    _count(cid, start)
    _order(cid, start, order)
    _gather(order, x, v, sp, pid, x2, v2, sp2, pid2)
