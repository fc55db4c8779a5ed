"""Cells of the walled box (dsmc_check.spatial.cells, engine): the accessible volume of a cell
crossed by the harmonic wall, and the collision rate per pair there, which must be the Kac rate
of that accessible area (docs/spatial.md#the-dense-bottom-layer)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check.spatial import cells as CL
from dsmc_check.spatial import walls as W
from dsmc_check.spatial.engine import Engine


def test_accessible_volumes_of_rows_crossed_by_the_wall():
    edges = np.linspace(0.0, 2.0, 9)                       # rows of 0.25
    vol = np.empty(3 * 8)                                 # 3 cells per row
    CL.accessible_volumes(edges, 0.5, 0.6, vol)
    per_row = vol.reshape(8, 3)
    assert np.all(per_row == per_row[:, :1])
    floor = CL.MIN_ACCESSIBLE_FRACTION * 0.25 * 0.5
    np.testing.assert_allclose(per_row[:, 0], [floor, floor, 0.15 * 0.5] + [0.125] * 5,
                               rtol=1e-12)
    CL.accessible_volumes(edges, 0.5, 0.0, vol)
    np.testing.assert_allclose(vol, 0.125, rtol=1e-15)


def _pair_engine(y_wall, kval):
    """Two equal disks at y = 0.7 with v = (+-1, 0) (|g| = 2, kept by elastic collisions) in
    row [0.5, 0.75) of a box 1 x 4 with a harmonic wall (A = 1, omega = 1) at y_wall."""
    box = np.array([1.0, 4.0])
    x = np.array([[0.3, 0.7], [0.6, 0.7]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0]])
    spp = np.zeros((1, 4))
    spp[0, 0] = 1.0
    wp = W.wall_params(W.BOTTOM_HARMONIC, 1.0, amp=1.0, omega=1.0, alpha_w=1.0)
    eng = Engine(x, v, np.zeros(2, dtype=np.int64), box, np.ones(1), np.ones((1, 1)), spp,
                 0.1, (1, 16), mode="walls", wp=wp, rule="hard_sphere",
                 kmat=np.full((1, 1), kval), nchunk=4, no_repeat=False)
    eng.t = math.asin(y_wall - 1.0)                      # Y_w(t) = 1 + sin t = y_wall
    return eng


@pytest.mark.parametrize("y_wall, accessible", [(0.625, 0.125), (0.2, 0.25)])
def test_collision_rate_per_pair_uses_the_area_above_the_wall(y_wall, accessible):
    """Collisions of the pair over many steps = k |g| dt / (accessible area) per step, Poisson:
    with the wall across half the row the rate doubles (the full cell area would halve it)."""
    kval, calls = 0.5, 2000
    eng = _pair_engine(y_wall, kval)
    rate = kval * 2.0 / accessible
    for k in range(calls):
        eng._collide(np.uint64(1000 + k))
    expected = rate * eng.dt * calls
    got = eng.n_coll.sum()
    assert abs(got - expected) < 4.0 * math.sqrt(expected), (got, expected)
    np.testing.assert_allclose(np.abs(eng.v[:, 0]) ** 2 + eng.v[:, 1] ** 2, 1.0, rtol=1e-12)
