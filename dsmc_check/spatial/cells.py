"""Cell lists: uniform cells per axis, a counting sort that reorders the particle arrays by cell.

Cell ``(i_0, ..., i_{d-1})`` with ``i_k = floor(x_k n_k / L_k)`` has the flat index
``i_0 + n_0 (i_1 + n_1 i_2)``.  :func:`sort_particles` computes every particle's cell, counts them,
and moves ``x, v, sp, pid, last`` into cell order (a stable counting sort, O(N + cells)), so that
the particles of cell ``c`` are ``start[c]:start[c+1]`` and contiguous in memory.

Parallel counting sort: the particles are cut into ``B`` contiguous blocks (one per thread);
each block counts its particles per cell (``counts[b, c]``), the offsets
``start[c] + sum_{b' < b} counts[b', c]`` give every block its own slots in every cell, and each
block scatters its particles into them in their order.  The result is the unique stable order
(by cell, then by the previous position), so it does not depend on ``B`` or the thread count.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .rng import JIT_OPTIONS, PARALLEL_OPTIONS

__all__ = ["cell_of", "sort_particles", "block_count", "accessible_volumes",
           "MIN_ACCESSIBLE_FRACTION"]

#: smallest accessible part of a cell crossed by the moving wall, as a fraction of the cell
#: (a particle resting on the wall in a cell that the wall covers almost entirely must not
#: collide at a rate that diverges as the accessible part goes to 0)
MIN_ACCESSIBLE_FRACTION = 0.05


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
def _count_blocks(x, box, nc, cid, counts):
    """Cell of every particle (``cid``) and ``counts[b, c]``: particles of block b in cell c."""
    nb = counts.shape[0]
    n = x.shape[0]
    for b in prange(nb):
        counts[b, :] = 0
        for p in range(b * n // nb, (b + 1) * n // nb):
            c = cell_of(x[p], box, nc)
            cid[p] = c
            counts[b, c] += 1


@njit(**JIT_OPTIONS)
def _offsets(counts, start):
    """``start`` (ncell + 1,) cell starts; ``counts`` becomes each block's first slot per cell."""
    nb, ncell = counts.shape
    total = 0
    for c in range(ncell):
        start[c] = total
        for b in range(nb):
            k = counts[b, c]
            counts[b, c] = total
            total += k
    start[ncell] = total


@njit(**PARALLEL_OPTIONS)
def _scatter(cid, slots, x, v, sp, pid, last, x2, v2, sp2, pid2, last2):
    nb = slots.shape[0]
    n = x.shape[0]
    d = x.shape[1]
    for b in prange(nb):
        for p in range(b * n // nb, (b + 1) * n // nb):
            c = cid[p]
            q = slots[b, c]
            slots[b, c] = q + 1
            for k in range(d):
                x2[q, k] = x[p, k]
                v2[q, k] = v[p, k]
            sp2[q] = sp[p]
            pid2[q] = pid[p]
            last2[q] = last[p]


def sort_particles(x, v, sp, pid, last, box, nc, cid, start, counts, x2, v2, sp2, pid2, last2):
    """Sort by cell: fills ``start`` (ncell + 1,) and writes the reordered arrays into
    ``x2, v2, sp2, pid2, last2`` (the caller swaps the buffers).  ``cid`` (N,) and ``counts``
    (B, ncell) are work arrays; B, the number of blocks, is free (the result is the same)."""
    _count_blocks(x, box, nc, cid, counts)
    _offsets(counts, start)
    _scatter(cid, counts, x, v, sp, pid, last, x2, v2, sp2, pid2, last2)


def block_count(threads: int, n: int) -> int:
    """Blocks of the parallel sort: one per available thread, at least 4096 particles each."""
    return int(max(1, min(int(threads), n // 4096)))



@njit(**JIT_OPTIONS)
def accessible_volumes(row_edges, base, y_floor, vol):
    """Accessible volume of every cell when the region below ``y_floor`` is closed (the harmonic
    wall at its current height ``Y_w(t)``): for cell ``c`` in height row ``r = c // n_low``
    (``n_low = vol.size // (row_edges.size - 1)`` cells per row, ``base`` the product of their
    horizontal widths), ``vol[c] = base * max(e_{r+1} - max(e_r, y_floor), f (e_{r+1} - e_r))``
    with ``f`` = :data:`MIN_ACCESSIBLE_FRACTION` (rows wholly above the wall: the full cell)."""
    nr = row_edges.shape[0] - 1
    nlow = vol.shape[0] // nr
    for r in range(nr):
        lo = row_edges[r]
        hi = row_edges[r + 1]
        h = hi - max(lo, y_floor)
        h = max(h, MIN_ACCESSIBLE_FRACTION * (hi - lo))
        for c in range(r * nlow, (r + 1) * nlow):
            vol[c] = base * h
