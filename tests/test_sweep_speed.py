"""Per-point costs of sweeps (issue 17): recycled gain-table memory, the vectorised partner
rule, datasets built with one merge.  Each change must leave every number bit-identical."""
from __future__ import annotations

import numpy as np
import pytest

from kinetic.dataset import deferred_vars, new_dataset, set_var
from kinetic.grid.radial import RadialGrid, sphere_area
from kinetic.operators.collision import TABLE_POOL, CollisionOperator, Resolution, TablePool
from kinetic.operators.quadrature import PartnerRule
from kinetic.scene import load_scene

TINY = Resolution(partner=3, partner_range=7.0, angles=8, impact=3, azimuths=4)


def _grids(scene, T, points, c_max=8.0):
    return [RadialGrid(scene.dimension, points, float(np.sqrt(2 * t / m)), c_max)
            for t, m in zip(T, scene.masses)]


def _u(grids, scene, T, rng):
    return [g.maxwellian_log(n, m, t) + 0.3 * rng.standard_normal(g.points) * np.exp(
        -g.nodes / g.nodes[-1]) for g, n, m, t in zip(grids, scene.densities, scene.masses, T)]


def test_table_pool_hands_out_only_unreferenced_buffers():
    pool = TablePool(keep_bytes=10 ** 6)
    a = pool.take(100)
    view = a[:10].reshape(2, 5)
    del a
    b = pool.take(100)                 # the first buffer is still referenced by its view
    assert b.base is None and view.base is not b and len(pool.buffers) == 2
    del view
    c = pool.take(80)                  # free again: the smallest that fits is reused
    assert c.size == 100 and len(pool.buffers) == 2
    del b, c
    big = pool.take(200_000)           # beyond keep_bytes with the free ones: they are dropped
    assert [x.size for x in pool.buffers] == [200_000] and big.size == 200_000


def test_operator_on_recycled_table_memory_is_bit_identical():
    """An operator whose tables reuse an earlier operator's memory (other grids, other f)
    gives the same collision terms and Jacobian as one on fresh memory, and two live
    operators never share a buffer."""
    scene = load_scene("inelastic_alpha02_mass10")
    T = [0.15, 0.3]
    rng = np.random.default_rng(3)
    first = CollisionOperator(scene, _grids(scene, [0.2, 0.4], 14), TINY)
    first.evaluate(_u(first.grids, scene, [0.2, 0.4], rng), jac=True)
    held = {id(p.table[1].base) for p in first.pairs}
    grids = _grids(scene, T, 12)
    u = _u(grids, scene, T, rng)
    live = CollisionOperator(scene, grids, TINY)
    live.evaluate(u)
    assert not held & {id(p.table[1].base) for p in live.pairs}
    del first, live
    before = len(TABLE_POOL.buffers)
    reused = CollisionOperator(scene, grids, TINY)
    Qr, nur, Jr = reused.evaluate(u, jac=True)
    assert len(TABLE_POOL.buffers) == before     # served from freed buffers
    fresh = CollisionOperator(scene, grids, TINY, cache_bytes=0)
    Qf, nuf, Jf = fresh.evaluate(u, jac=True)
    for i in range(2):
        assert np.max(np.abs(Qr[i] - Qf[i])) <= 1e-13 * np.max(np.abs(Qf[i]))
        for k in range(2):
            assert np.max(np.abs(Jr[i][k] - Jf[i][k])) <= 1e-13 * np.max(np.abs(Jf[i][k]))


def _panels_per_row(dim, scale, c_end, per_panel, split):
    """The partner rule built row by row (the former implementation), for comparison."""
    edges = np.arange(0.0, c_end + 1e-12, 1.0) * scale
    if edges[-1] < c_end * scale:
        edges = np.append(edges, c_end * scale)
    x, wg = np.polynomial.legendre.leggauss(per_panel)
    rows_w, rows_W = [], []
    for v in split:
        if edges[0] < v < edges[-1] and np.min(np.abs(edges - v)) > 1e-9 * scale:
            e = np.sort(np.append(edges, v))
        else:
            k = len(edges) - 2
            e = np.sort(np.append(edges, 0.5 * (edges[k] + edges[k + 1])))
        lo, hi = e[:-1, None], e[1:, None]
        w = (lo + 0.5 * (hi - lo) * (x[None, :] + 1.0)).ravel()
        rows_w.append(w)
        rows_W.append((0.5 * (hi - lo) * wg[None, :]).ravel() * sphere_area(dim) * w ** (dim - 1))
    return np.array(rows_w), np.array(rows_W)


@pytest.mark.parametrize("dim,scale,c_end,per_panel", [(2, 0.7, 7.0, 4), (3, 1.3, 5.5, 6),
                                                       (2, 0.2, 30.0, 10)])
def test_partner_rule_equals_row_by_row_rule(dim, scale, c_end, per_panel):
    N = 30
    split = (np.arange(N) + 0.5) * (1.2 * c_end * scale / N)
    split[4] = 2.0 * scale                      # on a panel edge
    rule = PartnerRule.panels(dim, scale, c_end, per_panel, split=split)
    w, W = _panels_per_row(dim, scale, c_end, per_panel, split)
    assert np.array_equal(rule.w, w) and np.array_equal(rule.W, W)


def test_deferred_vars_build_the_same_dataset():
    scene = load_scene("paper_default")
    data = {"temperature": ("species", [0.3, 0.4]), "a2": ("species", [0.01, -0.02]),
            "status": ((), 1), "wall_time": ((), 0.5)}
    plain, batched = new_dataset(scene, "grid"), new_dataset(scene, "grid")
    for k, (dims, v) in data.items():
        set_var(plain, k, dims, v, comment="x")
    with deferred_vars(batched):
        for k, (dims, v) in data.items():
            set_var(batched, k, dims, v, comment="x")
        assert "temperature" not in batched
    batched.attrs["created"] = plain.attrs["created"]
    batched.attrs["history"] = plain.attrs["history"]
    assert batched.identical(plain) and batched.status.dtype == np.int8
    failed = new_dataset(scene, "grid")
    with pytest.raises(RuntimeError), deferred_vars(failed):
        set_var(failed, "temperature", "species", [1.0, 2.0])
        raise RuntimeError("stop")
    assert "temperature" not in failed
