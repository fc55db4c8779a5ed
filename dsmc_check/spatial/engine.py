"""Spatial DSMC engine: particles with positions in a box, cell lists, bath, collisions.

Physics: docs/physics.md#collision-rule (corrected collision rule) and 4 (exact Ornstein-Uhlenbeck bath);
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
adds a branch to :func:`select_stream` and to :func:`mode_params` and nothing else.
Implemented here: ``"periodic"`` (flight.stream_periodic: free flight + exact OU bath, all axes
periodic).  ``"walls"`` comes from walls.py (x periodic, y walls, gravity parabolas).

Particles and weights: the simulated particles stand each for ``weight`` real particles
(``weight = n V / N_sim``, n the kinetic number density of the scene, V the box volume; all
species share one weight), so collision rates per simulated pair are
``sigma_ij^(d-1) B_1 |g| weight / V_cell`` and the accuracy is set by the simulated number.
``V_cell`` is the part of the cell the particles can reach at the collision step's time (the
middle of the step): the full cell, except for cells crossed by the harmonic wall
``Y_w(t) = A (1 + sin(omega t))``, whose part above the wall (never below
cells.MIN_ACCESSIBLE_FRACTION of the cell) is recomputed every step (cells.accessible_volumes);
otherwise collisions next to the moving wall would be under-counted by the covered fraction.

Reproducibility: the driver draws one uint64 key per engine call from
``numpy.random.SeedSequence(seed)``; every kernel derives its per-block/per-chunk states from it
(rng.py), so the same seed gives the same output bit for bit, for any thread count.
"""
from __future__ import annotations

import numba
import numpy as np

__all__ = ["select_stream", "mode_params", "Engine", "PARALLEL_MIN_PARTICLES"]

#: below this many particles the kernels run on one thread (a parallel region costs ~10 us on
#: an idle machine and was measured at 35-50 ms on the oversubscribed 2-core development
#: machine, more than the whole step of 2e4 particles)
PARALLEL_MIN_PARTICLES = 100_000


def select_stream(mode: str):
    """The stream function (interface in the module docstring) for boundary ``mode``.

    ``"periodic"``: all axes periodic, free flight with the exact bath propagator.
    """
    if mode == "periodic":
        from .flight import stream_periodic
        return stream_periodic
    if mode == "walls":
        from .walls import stream_walls
        return stream_walls
    raise ValueError(f"mode = {mode!r}: unknown boundary mode; allowed: 'periodic', 'walls'")


def mode_params(scene, mode: str) -> np.ndarray:
    """The ``wp`` array of the stream function of ``mode`` for ``scene`` (periodic: unused)."""
    if mode == "periodic":
        return np.zeros(1)
    if mode == "walls":
        from .walls import params_from_scene
        return params_from_scene(scene)
    raise ValueError(f"mode = {mode!r}: unknown boundary mode; allowed: 'periodic', 'walls'")


def _moving_wall(mode, wp):
    """``(A, omega)`` of a harmonic bottom wall of ``mode``'s parameters ``wp``, else None."""
    if mode != "walls":
        return None
    from .walls import BOTTOM_HARMONIC, WP_AMP, WP_KIND, WP_OMEGA
    if int(wp[WP_KIND]) != BOTTOM_HARMONIC or not wp[WP_AMP] > 0:
        return None
    return float(wp[WP_AMP]), float(wp[WP_OMEGA])


class Engine:
    """State and work buffers of one spatial DSMC run (plain arrays; the driver builds it).

    x, v (N, d), sp (N,) int64: initial positions (inside the box), velocities, species.
    box (d,): lengths; masses (S,); alpha (S, S) restitution; spp (S, 4) as in the stream
    interface; mode: boundary mode for :func:`select_stream`; wp: its parameters.
    cells (d,) int: cells per axis.  rule: "hard_sphere" (``kmat`` (S, S) =
    sigma_ij^(d-1) B_1 w) or "fixed_rate" (``tau_c``, ``radius`` r_B, ``periodic`` (d,) flags).
    dt: time step.  nchunk: fixed number of cell chunks (parallel pieces) of hard_sphere.
    no_repeat: hard_sphere's no-immediate-repeat rule (collide.py).
    threads: numba threads for the kernels (default: 1 below :data:`PARALLEL_MIN_PARTICLES`
    particles, else numba's default); results do not depend on it.
    fine_rows: None (uniform cells), or adapted height rows (hard_sphere only): ``cells[-1]``
    rows with edges on a grid of ``fine_rows`` sub-rows, placed by :meth:`adapt_rows` so that
    the rows hold about equal numbers of particles (cells.equal_count_rows; first placed from
    the initial positions).
    """

    def __init__(self, x, v, sp, box, masses, alpha, spp, dt, cells, mode="periodic", wp=None,
                 rule="hard_sphere", kmat=None, tau_c=None, radius=None, periodic=None,
                 nchunk=64, threads=None, no_repeat=True, fine_rows=None):
        self.x = np.ascontiguousarray(x, dtype=np.float64)
        self.v = np.ascontiguousarray(v, dtype=np.float64)
        self.sp = np.ascontiguousarray(sp, dtype=np.int64)
        n, d = self.x.shape
        self.pid = np.arange(n, dtype=np.int64)
        self.last = np.full(n, -1, dtype=np.int64)       # last collision partner (id)
        self._last2 = np.empty_like(self.last)
        self.no_repeat = int(bool(no_repeat))
        self.box = np.asarray(box, dtype=np.float64)
        self.masses = np.asarray(masses, dtype=np.float64)
        self.alpha = np.ascontiguousarray(alpha, dtype=np.float64)
        self.spp = np.ascontiguousarray(spp, dtype=np.float64)
        self.dt = float(dt)
        self.nc = np.asarray(cells, dtype=np.int64)
        self.ncell = int(np.prod(self.nc))
        self.vcell = float(np.prod(self.box / self.nc))
        self.mode = mode
        self.wp = np.zeros(1) if wp is None else np.asarray(wp, dtype=np.float64)
        self._stream = select_stream(mode)
        self.t = 0.0
        self._cell_volumes(mode, rule, fine_rows)
        self.rule = rule
        ns = self.masses.size
        self.nchunk = int(nchunk) if rule == "hard_sphere" else 1
        if rule == "hard_sphere":
            self.kmat = np.ascontiguousarray(kmat, dtype=np.float64)
        elif rule == "fixed_rate":
            self.prob = self.dt / float(tau_c)
            self.radius = float(radius)
            self.periodic = np.asarray(periodic if periodic is not None else np.ones(d),
                                       dtype=np.int64)
            self.reach = np.ceil(self.radius / (self.box / self.nc) - 1e-12).astype(np.int64)
            self.buf_i = np.empty(n, dtype=np.int64)
            self.buf_w = np.empty(n)
        else:
            raise ValueError(f"rule = {rule!r}: allowed 'hard_sphere', 'fixed_rate'")
        if threads is None:
            threads = 1 if n < PARALLEL_MIN_PARTICLES else numba.config.NUMBA_NUM_THREADS
        self.threads = max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS))
        # accumulators (reset by the driver)
        self.acc = np.zeros((ns, 4))
        self.e_coll = np.zeros((self.nchunk, ns))
        self.w4_coll = np.zeros((self.nchunk, ns))
        self.n_coll = np.zeros((self.nchunk, ns, ns), dtype=np.int64)
        self.n_cand = np.zeros(self.nchunk, dtype=np.int64)
        self.n_init = np.zeros(ns, dtype=np.int64)
        self.n_lonely = np.zeros(1, dtype=np.int64)
        # sort buffers
        from .cells import block_count
        self.cid = np.empty(n, dtype=np.int64)
        self.start = np.zeros(self.ncell + 1, dtype=np.int64)
        self._counts = np.zeros((block_count(numba.config.NUMBA_NUM_THREADS, n), self.ncell), dtype=np.int64)
        self._x2 = np.empty_like(self.x)
        self._v2 = np.empty_like(self.v)
        self._sp2 = np.empty_like(self.sp)
        self._pid2 = np.empty_like(self.pid)
        self.sort()

    def _cell_volumes(self, mode, rule, fine_rows):
        """Cell geometry beyond uniform cells: the moving wall's accessible volumes and the
        adapted height rows (class docstring); ``vol`` stays None for uniform full cells."""
        self.vol = None                                  # per-cell volumes (None: vcell)
        self._wall = _moving_wall(mode, self.wp) if rule == "hard_sphere" else None
        self.row_table = None                            # adapted rows: sub-row -> row
        self.row_edges = np.linspace(0.0, self.box[-1], int(self.nc[-1]) + 1)
        self._base = float(np.prod(self.box[:-1] / self.nc[:-1]))
        if self._wall is not None:
            self.vol = np.full(self.ncell, self.vcell)
        if fine_rows is not None:
            if rule != "hard_sphere":
                raise ValueError(f"fine_rows = {fine_rows!r}: adapted height rows need the "
                                 "hard_sphere rule (fixed_rate searches uniform cells)")
            if not int(fine_rows) >= int(self.nc[-1]):
                raise ValueError(f"fine_rows = {fine_rows!r}: need at least as many sub-rows "
                                 f"as rows ({int(self.nc[-1])})")
            self.n_fine = int(fine_rows)
            self.vol = np.empty(self.ncell)
            self.adapt_rows()

    def reset_accumulators(self):
        for a in (self.acc, self.e_coll, self.w4_coll, self.n_coll, self.n_cand, self.n_init,
                  self.n_lonely):
            a[...] = 0

    def sort(self):
        """Reorder the particles by cell (cells.sort_particles) and swap the buffers."""
        from .cells import sort_particles
        before = numba.get_num_threads()
        numba.set_num_threads(self.threads)
        try:
            sort_particles(self.x, self.v, self.sp, self.pid, self.last, self.box, self.nc,
                           self.cid, self.start, self._counts, self._x2, self._v2, self._sp2,
                           self._pid2, self._last2, self.row_table)
        finally:
            numba.set_num_threads(before)
        self.x, self._x2 = self._x2, self.x
        self.v, self._v2 = self._v2, self.v
        self.sp, self._sp2 = self._sp2, self.sp
        self.pid, self._pid2 = self._pid2, self.pid
        self.last, self._last2 = self._last2, self.last

    def _flight(self, h, key):
        # THE call site of the stream function (one per mode, select_stream)
        self._stream(self.x, self.v, self.sp, h, self.t, self.box, self.spp, self.wp,
                     np.uint64(key), self.acc)
        self.t += h

    def _collide(self, key):
        from . import collide as C
        if self.rule == "hard_sphere":
            self.update_volumes()
            C.collide_hard_sphere(self.v, self.sp, self.start, self.kmat, self.vcell, self.alpha,
                                  self.masses, self.dt, np.uint64(key), self.nchunk, self.e_coll,
                                  self.w4_coll, self.n_coll, self.n_cand, self.pid, self.last,
                                  self.no_repeat, self.vol)
        else:
            C.collide_fixed_rate(self.x, self.v, self.sp, self.start, self.nc, self.box,
                                 self.periodic, self.reach, self.radius, self.prob, self.alpha,
                                 self.masses, np.uint64(key), self.e_coll, self.w4_coll,
                                 self.n_coll, self.n_init, self.n_lonely, self.buf_i, self.buf_w)

    def adapt_rows(self):
        """Place the adapted height rows (``fine_rows``) so that they hold about equal numbers
        of the current particles (cells.equal_count_rows), and their volumes; the next step's
        sort uses them."""
        from .cells import equal_count_rows
        self.row_table, self.row_edges = equal_count_rows(
            self.x[:, -1], float(self.box[-1]), int(self.nc[-1]), self.n_fine)
        self.update_volumes(force=True)

    def update_volumes(self, force=False):
        """The accessible cell volumes ``vol`` at the current time ``t``: rows above the
        harmonic wall's height ``Y_w(t)`` (nothing to do without a moving wall or adapted
        rows; ``force``: recompute after the rows changed)."""
        if self._wall is None and not force:
            return
        from .cells import accessible_volumes
        y_w = -1.0
        if self._wall is not None:
            from .walls import wall_position
            y_w, _ = wall_position(self.t, self._wall[0], self._wall[1])
        accessible_volumes(self.row_edges, self._base, y_w, self.vol)

    def advance(self, n_steps: int, keys) -> None:
        """``n_steps`` Strang steps ``F(dt/2) C(dt) F(dt/2)`` with the inner half flights fused;
        ``keys``: at least ``2 n_steps + 1`` uint64 keys.  Ends synchronised."""
        dt = self.dt
        before = numba.get_num_threads()
        numba.set_num_threads(self.threads)
        try:
            self._flight(0.5 * dt, keys[0])
            for s in range(n_steps):
                self.sort()
                self._collide(keys[2 * s + 1])
                self._flight(dt if s < n_steps - 1 else 0.5 * dt, keys[2 * s + 2])
        finally:
            numba.set_num_threads(before)
