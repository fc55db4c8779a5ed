"""Counter-based seeding of the spatial DSMC's random streams (reproducible for any thread count).

Every parallel piece of work (a block of particles in a flight, a chunk of cells in a collision
step, one snapshot's sampling) gets its own xoshiro256** state (the generator of
``dsmc_check.kernels``), derived from a 64-bit ``key`` (one per engine call, drawn by the driver
from ``numpy.random.SeedSequence(seed)``) and the piece's index by SplitMix64 (Steele, Lea &
Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014; the seeding recommended by
Blackman & Vigna).  The work is cut into pieces of fixed size, never by thread, so a run is
bit-for-bit the same with 1 or 2 threads.

The register-held generator steps are those of :mod:`dsmc_check.kernels` (``_xo_next``,
``_xo_uniform``, ``_xo_normal``), re-exported here for the spatial kernels.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..kernels import JIT_INLINE, JIT_OPTIONS, _xo_below, _xo_next, _xo_normal, _xo_uniform  # noqa: F401

__all__ = ["splitmix64", "block_state", "JIT_OPTIONS", "JIT_INLINE", "PARALLEL_OPTIONS",
           "_xo_next", "_xo_uniform", "_xo_normal", "_xo_below"]

#: JIT options of the parallel (prange) spatial kernels
PARALLEL_OPTIONS = dict(JIT_OPTIONS, parallel=True)


@njit(**JIT_INLINE)
def splitmix64(z):
    """One SplitMix64 output for the uint64 counter ``z`` (returns ``(output, z + golden)``)."""
    z = z + np.uint64(0x9E3779B97F4A7C15)
    r = z
    r = (r ^ (r >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    r = (r ^ (r >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return r ^ (r >> np.uint64(31)), z


@njit(**JIT_INLINE)
def block_state(key, index):
    """xoshiro256** state ``(s0, s1, s2, s3)`` for piece ``index`` of the call keyed ``key``
    (both uint64-convertible): four SplitMix64 outputs of the counter ``key ^ mix(index)``."""
    h, _ = splitmix64(np.uint64(index) * np.uint64(0xD1B54A32D192ED03))
    z = np.uint64(key) ^ h
    s0, z = splitmix64(z)
    s1, z = splitmix64(z)
    s2, z = splitmix64(z)
    s3, z = splitmix64(z)
    if s0 == 0 and s1 == 0 and s2 == 0 and s3 == 0:
        s0 = np.uint64(0x9E3779B97F4A7C15)
    return s0, s1, s2, s3
