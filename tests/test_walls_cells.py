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


def test_equal_count_rows_follow_the_density():
    """Barometric heights: every adapted row holds N / n_rows particles up to one sub-row's
    content; rows are thin at the floor and tall above; the table maps sub-rows to rows."""
    rng = np.random.default_rng(3)
    y = rng.exponential(1.0, 20000)
    y = y[y < 10.0]
    table, edges = CL.equal_count_rows(y, 10.0, 20, 640)
    assert edges[0] == 0.0 and edges[-1] == 10.0 and np.all(np.diff(edges) > 0)
    np.testing.assert_allclose(edges * 64.0, np.rint(edges * 64.0), atol=1e-9)   # on the grid
    per_row = np.histogram(y, edges)[0]
    sub = np.histogram(y, np.linspace(0, 10, 641))[0]
    assert np.all(np.abs(per_row - y.size / 20) <= sub.max() + 1)
    w = np.diff(edges)
    assert w[0] < 0.1 and w[-1] > 2.0
    np.testing.assert_array_equal(np.bincount(table), np.rint(w * 64.0).astype(int))
    # every particle's row from the table is the row whose edges contain it
    r = table[np.minimum((y * 64.0).astype(int), 639)]
    assert np.all((edges[r] <= y + 1e-12) & (y < edges[r + 1] + 1e-12))
    # all heights in one sub-row: every row keeps one sub-row at least
    table, edges = CL.equal_count_rows(np.full(100, 0.01), 10.0, 5, 50)
    assert np.all(np.diff(edges) >= 0.2 - 1e-12) and table.max() == 4
    with pytest.raises(ValueError, match="n_rows"):
        CL.equal_count_rows(y, 10.0, 20, 10)


def test_engine_sorts_into_adapted_rows():
    rng = np.random.default_rng(4)
    n = 3000
    box = np.array([4.0, 8.0])
    x = np.column_stack([rng.uniform(0, 4, n), np.minimum(rng.exponential(0.7, n), 7.99)])
    v = rng.normal(0, 1, (n, 2))
    spp = np.zeros((1, 4))
    spp[0, 0] = 1.0
    wp = W.wall_params(W.BOTTOM_THERMAL, 1.0, t_wall=1.0)
    eng = Engine(x, v, np.zeros(n, dtype=np.int64), box, np.ones(1), np.ones((1, 1)), spp,
                 0.01, (4, 10), mode="walls", wp=wp, rule="hard_sphere",
                 kmat=np.full((1, 1), 0.01), fine_rows=160)
    counts = np.diff(eng.start).reshape(10, 4).sum(axis=1)
    sub = np.histogram(x[:, 1], np.linspace(0, 8, 161))[0]
    assert np.all(np.abs(counts - n / 10) <= sub.max() + 1)
    assert np.diff(eng.row_edges)[0] < 0.2 and np.diff(eng.row_edges)[-1] > 1.0
    row = np.repeat(np.arange(10), np.diff(eng.start).reshape(10, 4).sum(axis=1))
    y = eng.x[:, 1]
    assert np.all((eng.row_edges[row] <= y + 1e-12) & (y < eng.row_edges[row + 1] + 1e-12))
    assert eng.vol.sum() == pytest.approx(32.0, rel=1e-12)
    np.testing.assert_allclose(eng.vol.reshape(10, 4)[:, 0], np.diff(eng.row_edges))
    with pytest.raises(ValueError, match="fine_rows"):
        Engine(x, v, np.zeros(n, dtype=np.int64), box, np.ones(1), np.ones((1, 1)), spp, 0.01,
               (4, 10), mode="walls", wp=wp, rule="hard_sphere", kmat=np.ones((1, 1)),
               fine_rows=5)


def test_walled_run_with_adapted_rows_books_energy_and_keeps_particles():
    """Inelastic mixture, thermal floor, adapted rows: per batch, wall input + collisional
    change = change of the mechanical energy; numbers fixed; nobody leaves; collisions happen."""
    from kinetic.scene import Scene
    from dsmc_check.spatial.walled_driver import run_walled

    scene = Scene.from_dict({
        "name": "walled_rows", "system": {"dimension": 2},
        "space": {"box": [6.0, 10.0], "boundaries": ["periodic", "walls"], "gravity": 1.0,
                  "bottom_wall": {"kind": "thermal", "temperature": 4.0},
                  "top_wall": {"kind": "elastic"}},
        "collisions": {"restitution": 0.8}, "bath": {"recipe": "none"},
        "species": [{"name": "a", "mass": 0.5, "diameter": 1.0, "number": 100},
                    {"name": "b", "mass": 2.0, "diameter": 1.0, "number": 100}]})
    res = run_walled(scene, particles=600, time=40.0, burn_in=5.0, dt=0.02, sample_every=5,
                     bins=10, seed=5, rows="adapted")
    de = np.diff(res["mech_energy"], axis=0).sum(axis=1)
    booked = (res["wall_power"].sum(axis=1) - res["dissipation"].sum(axis=1)) * res["batch_time"]
    np.testing.assert_allclose(booked, de, atol=1e-9 * res["mech_energy"].sum(axis=1).max())
    assert res["outside"] == 0 and np.all(res["dissipation"] > 0)
    counts = res["sums"][..., 0].sum(axis=(0, 1, 3))
    np.testing.assert_array_equal(counts, res["n_sim"] * res["snaps"].sum())
    with pytest.raises(ValueError, match="rows"):
        run_walled(scene, particles=600, time=1.0, rows="graded")


def test_packing_fraction_profile_and_the_dense_layer_message():
    """phi(y) = sum_i n_i(y) (pi/4) sigma_i^2 in 2-D, per species' own diameter (the walled
    result's message names the height below which phi > DILUTE_LIMIT)."""
    import math

    from dsmc_check.spatial.profiles import packing_fraction
    from kinetic.scene import load_scene

    sc = load_scene("paper_wall_thermal").with_fields({"species[1].diameter": 2.0})
    n = np.array([[0.4, 0.01], [0.1, 0.001]])
    np.testing.assert_allclose(packing_fraction(sc, n),
                               math.pi / 4 * (n[0] * 1.0 + n[1] * 4.0), rtol=1e-14)
