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

Adapted height rows (the walled box's dense floor layer, docs/spatial.md#the-dense-bottom-layer):
the last axis (height) may instead be cut into rows of unequal heights whose edges lie on a fine
uniform grid of ``n_f`` sub-rows; an integer table ``row[f]`` maps sub-row
``f = floor(y n_f / L_y)`` to its row, so that finding a cell stays O(1)
(:func:`cell_of_rows`).  :func:`equal_count_rows` places the edges so that every row holds about
the same number of particles: in 2-D the rows then scale like the local mean free path
``lambda ~ 1/n``, thin in the dense layer and tall in the dilute gas above.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .rng import JIT_INLINE, JIT_OPTIONS, PARALLEL_OPTIONS

__all__ = ["cell_of", "cell_of_rows", "sort_particles", "block_count", "accessible_volumes",
           "equal_count_rows", "MIN_ACCESSIBLE_FRACTION"]

#: smallest accessible part of a cell crossed by the moving wall, as a fraction of the cell
#: (a particle resting on the wall in a cell that the wall covers almost entirely must not
#: collide at a rate that diverges as the accessible part goes to 0)
MIN_ACCESSIBLE_FRACTION = 0.05


@njit(**JIT_INLINE)
def _uniform_index(xp, box, nc, axes):
    """``(index, stride)``: the flat index of ``xp`` over its first ``axes`` axes (uniform
    cells) and the stride of the next axis."""
    idx = 0
    mul = 1
    for k in range(axes):
        ik = int(xp[k] * nc[k] / box[k])
        if ik >= nc[k]:
            ik = nc[k] - 1
        elif ik < 0:
            ik = 0
        idx += mul * ik
        mul *= nc[k]
    return idx, mul


@njit(**JIT_OPTIONS)
def cell_of(xp, box, nc):
    """Flat cell index of the position ``xp`` (d,)."""
    return _uniform_index(xp, box, nc, xp.shape[0])[0]


@njit(**JIT_OPTIONS)
def cell_of_rows(xp, box, nc, table):
    """Flat cell index of ``xp`` (d,) with uniform cells on the first d-1 axes and the height
    row ``table[floor(y n_f / L_y)]`` (``table`` (n_f,) int64, rows 0..nc[d-1]-1)."""
    d = xp.shape[0]
    idx, mul = _uniform_index(xp, box, nc, d - 1)
    nf = table.shape[0]
    f = int(xp[d - 1] * nf / box[d - 1])
    if f >= nf:
        f = nf - 1
    elif f < 0:
        f = 0
    return idx + mul * table[f]


@njit(**PARALLEL_OPTIONS)
def _count_blocks_rows(x, box, nc, table, cid, counts):
    """:func:`_count_blocks` with adapted height rows (:func:`cell_of_rows`)."""
    nb = counts.shape[0]
    n = x.shape[0]
    for b in prange(nb):
        counts[b, :] = 0
        for p in range(b * n // nb, (b + 1) * n // nb):
            c = cell_of_rows(x[p], box, nc, table)
            cid[p] = c
            counts[b, c] += 1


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


def sort_particles(x, v, sp, pid, last, box, nc, cid, start, counts, x2, v2, sp2, pid2, last2,
                   table=None):
    """Sort by cell: fills ``start`` (ncell + 1,) and writes the reordered arrays into
    ``x2, v2, sp2, pid2, last2`` (the caller swaps the buffers).  ``cid`` (N,) and ``counts``
    (B, ncell) are work arrays; B, the number of blocks, is free (the result is the same).
    ``table``: the sub-row -> row table of adapted height rows (None: uniform cells)."""
    if table is None:
        _count_blocks(x, box, nc, cid, counts)
    else:
        _count_blocks_rows(x, box, nc, table, cid, counts)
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


def equal_count_rows(y, height: float, n_rows: int, n_fine: int):
    """Height rows holding about equal numbers of the heights ``y``, edges on the fine grid.

    Returns ``(table, edges)``: ``table`` (n_fine,) int64 maps sub-row ``f`` (``[f, f+1) L_y /
    n_fine``) to its row; ``edges`` (n_rows + 1,) the row edges, ``edges[0] = 0``,
    ``edges[-1] = height``.  The upper edge of row ``r`` is the first sub-row edge below which
    at least ``(r + 1) N / n_rows`` heights lie; every row keeps at least one sub-row (so rows
    are never thinner than ``height / n_fine``)."""
    n_rows, n_fine = int(n_rows), int(n_fine)
    if n_rows < 1 or n_fine < n_rows:
        raise ValueError(f"n_rows = {n_rows}, n_fine = {n_fine}: need 1 <= n_rows <= n_fine")
    f = np.clip((np.asarray(y, dtype=np.float64) * n_fine / height).astype(np.int64), 0,
                n_fine - 1)
    cum = np.cumsum(np.bincount(f, minlength=n_fine))
    b = np.searchsorted(cum, cum[-1] * np.arange(1, n_rows) / n_rows, side="left") + 1
    b = np.concatenate([[0], b, [n_fine]]).astype(np.int64)
    for r in range(1, n_rows):                       # at least one sub-row per row
        b[r] = max(b[r], b[r - 1] + 1)
    for r in range(n_rows - 1, 0, -1):
        b[r] = min(b[r], b[r + 1] - 1)
    table = np.repeat(np.arange(n_rows, dtype=np.int64), np.diff(b))
    edges = b * (height / n_fine)
    edges[-1] = height
    return table, edges
