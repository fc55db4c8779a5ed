"""Spatial DSMC engine: particles with positions in a box, cell lists, bath, collisions.

Physics: PHYSICS.md sections 2 (corrected collision rule) and 4 (exact Ornstein-Uhlenbeck bath);
the paper's Sec. III B (periodic box) and Sec. IV (gravity, walls; dsmc_check/spatial/walls.py).

Time step (length ``dt``), Strang splitting

    Phi(dt) = F(dt/2) o C(dt) o F(dt/2)

* ``F(h)``, the *flight*: every particle moves for a time ``h`` with its velocity under the
  external force and the bath, exactly (for the bath: the joint Gaussian (x, v) propagator of the
  Ornstein-Uhlenbeck process, so the position update is consistent with the velocity update), and
  the boundary conditions are applied (periodic wrap, or the walls of walls.py).  ``F`` is ONE njit
  function chosen by :func:`select_stream` (the *stream function*, interface below).
* ``C(dt)``, collisions with positions frozen: particles are sorted into cells (counting sort,
  O(N)); each cell evolves by the Kac master equation of its own particles over ``dt``
  (dsmc_check/spatial/collide.py: hard_sphere by uniformisation with an exact per-cell majorant,
  no time-step bias in the selection; or the paper's fixed_rate rule).
Consecutive half flights between two samples are fused into one ``F(dt)`` (identical to repeating
``Phi``); the state is synchronised (the last half flight done) at every sample.  The splitting
error is O(dt^2) per unit time; its measured size is in tests/benchmarks/spatial_time_step.py.

STREAM FUNCTION INTERFACE (the contract with walls.py)
------------------------------------------------------
A stream function is an ``@njit`` function (it may use ``parallel=True`` / prange)

    stream(x, v, sp, h, t, box, spp, wp, key, acc) -> None

    x    (N, d) float64  positions, updated in place; on return every coordinate must lie in
                         [0, box[k]) (periodic axes wrapped; walls reflect/absorb-reemit).
    v    (N, d) float64  velocities, updated in place.
    sp   (N,) int64      species index of each particle (0..S-1); particles are in cell order,
                         which changes every step: never rely on the order or keep indices.
    h    float64         flight time (dt/2 or dt).
    t    float64         time at the start of the flight (the harmonic wall's phase uses it).
    box  (d,) float64    box lengths; axis d-1 is "y" (height) in 2-D, gravity acts along -y.
    spp  (S, 4) float64  per species: mass m_i, friction beta_i, T_b/m_i (stationary variance
                         per component, 0 without friction), D_i (velocity^2/time).
    wp   (K,) float64    mode parameters, built by the mode's ``*_params(scene)`` (for the
                         periodic box: unused, length 1).  walls.py defines its layout.
    key  uint64          random key of this call; derive one xoshiro256** state per FIXED block
                         of particles with ``rng.block_state(key, block)`` (never per thread),
                         so that results do not depend on the thread count.
    acc  (S, 4) float64  accumulators (add, never overwrite), per species i:
                         acc[i, 0] energy change by the bath, acc[i, 1] energy change by the
                         walls (injected, energy units, m/2 |v|^2), acc[i, 2] number of wall
                         collisions, acc[i, 3] free for the mode (walls: impulse on the bottom
                         wall along +y, or 0).

The engine calls the stream function at exactly one place, :meth:`Engine._flight`; a new mode
adds a branch to :func:`select_stream` (and its parameter builder) and nothing else.
Implemented here: ``"periodic"`` (flight.stream_periodic: free flight + exact OU bath, all axes
periodic).  ``"walls"`` comes from walls.py (x periodic, y walls, gravity parabolas).

Particles and weights: the simulated particles stand each for ``weight`` real particles
(``weight = n V / N_sim``, n the kinetic number density of the scene, V the box volume; all
species share one weight), so collision rates per simulated pair are
``sigma_ij^(d-1) B_1 |g| weight / V_cell`` and the accuracy is set by the simulated number.

Reproducibility: the driver draws one uint64 key per engine call from
``numpy.random.SeedSequence(seed)``; every kernel derives its per-block/per-chunk states from it
(rng.py), so the same seed gives the same output bit for bit, for any thread count.
"""
from __future__ import annotations

import numpy as np

__all__ = ["select_stream", "Engine"]


def select_stream(mode: str):
    """The stream function (interface in the module docstring) for boundary ``mode``.

    ``"periodic"``: all axes periodic, free flight with the exact bath propagator.
    """
    if mode == "periodic":
        from .flight import stream_periodic
        return stream_periodic
    raise ValueError(f"mode = {mode!r}: unknown boundary mode; allowed: 'periodic'")
