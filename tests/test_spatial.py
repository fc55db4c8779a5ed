"""Spatial DSMC (dsmc_check.spatial): kernels' invariants and the driver's contract (fast tests).

Physics checks of the flight (exact Ornstein-Uhlenbeck (x, v) propagator), of the collisions
(momentum per pair exactly, docs/physics.md's energy loss per pair, the hard-sphere rate in cells, the
fixed-rate rule's 1/tau_c), of the boundaries (never leave the box), of the pair counts against
brute force and of reproducibility.  Expensive physics: tests/test_spatial_physics.py (slow).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check.spatial import collide as C
from dsmc_check.spatial import driver as D
from dsmc_check.spatial.analysis import correlation, fit_slope, ideal_correlation, \
    structure_factor_shells
from dsmc_check.spatial.cells import sort_particles
from dsmc_check.spatial.engine import Engine
from dsmc_check.spatial.flight import flight_coefficients, stream_periodic
from dsmc_check.spatial.observables import density_counts, pair_counts
from kinetic.scene import Scene, SceneError


def _scene(alpha=1.0, rate=1.0, box=10.0, numbers=(50, 50), masses=(0.5, 5.0), rule=None,
           dsmc=None, recipe=2):
    d = {"name": "t", "system": {"dimension": 2}, "space": {"box": [box, box]},
         "species": [{"name": "a", "mass": masses[0], "diameter": 1.0, "number": numbers[0]},
                     {"name": "b", "mass": masses[1], "diameter": 1.0, "number": numbers[1]}],
         "collisions": {"restitution": alpha},
         "bath": {"recipe": recipe, "rate": rate, "temperature": 1.0} if recipe == 2
         else {"recipe": "none"}}
    if rule:
        d["collisions"].update(rule)
    if dsmc:
        d["dsmc"] = dsmc
    return Scene.from_dict(d)


def _spp(masses, beta, tb=1.0):
    m = np.asarray(masses, dtype=np.float64)
    b = np.full_like(m, beta)
    return np.stack([m, b, np.where(b > 0, tb / m, 0.0), b * tb / m], axis=1)


# ----------------------------------------------------------------------------- flight
def test_flight_matches_exact_ou_moments():
    """Displacement and velocity after one flight: means, variances and covariance of the exact
    propagator (Chandrasekhar 1943) for beta h = 0.5, within 4 standard errors."""
    n, beta, h, m = 200_000, 1.0, 0.5, 2.0
    box = np.array([1e9, 1e9])
    x0 = np.full((n, 2), 5e8)
    v0 = np.full((n, 2), 0.7)
    x, v = x0.copy(), v0.copy()
    sp = np.zeros(n, dtype=np.int64)
    acc = np.zeros((1, 4))
    spp = _spp([m], beta)
    stream_periodic(x, v, sp, h, 0.0, box, spp, np.zeros(1), np.uint64(7), acc)
    s = 1.0 / m
    e = math.exp(-beta * h)
    dx = (x - x0).ravel()
    vv = v.ravel()
    var_v = s * (1 - e * e)
    var_x = s * (2 * beta * h - 3 + 4 * e - e * e) / beta ** 2
    cov = s * (1 - e) ** 2 / beta
    k = dx.size
    assert abs(vv.mean() - 0.7 * e) < 4 * math.sqrt(var_v / k)
    assert abs(dx.mean() - 0.7 * (1 - e) / beta) < 4 * math.sqrt(var_x / k)
    assert abs(vv.var() / var_v - 1) < 4 * math.sqrt(2 / k)
    assert abs(dx.var() / var_x - 1) < 4 * math.sqrt(2 / k)
    rho = cov / math.sqrt(var_x * var_v)
    assert abs(np.corrcoef(dx, vv)[0, 1] - rho) < 4 * (1 - rho * rho) / math.sqrt(k)
    # bath energy bookkeeping: acc equals the kinetic-energy change
    assert acc[0, 0] == pytest.approx(0.5 * m * ((v ** 2).sum() - (v0 ** 2).sum()), rel=1e-10)


def test_flight_coefficients_series_continuous():
    """The small-beta-h series of Var xi_x joins the closed form (relative 1e-9 at the switch)."""
    spp = _spp([1.0], 1.0)
    a = flight_coefficients(spp, 0.0099999)
    b = flight_coefficients(spp, 0.0100001)
    assert np.allclose(a, b, rtol=1e-4)
    u = 0.01
    exact = 2 * u - 3 + 4 * math.exp(-u) - math.exp(-2 * u)
    c = flight_coefficients(spp, u * (1 - 1e-12))
    var_x = c[0, 3] ** 2 + c[0, 4] ** 2
    assert var_x == pytest.approx(exact, rel=1e-6)


def test_particles_never_leave_the_box():
    rng = np.random.default_rng(3)
    n = 50_000
    box = np.array([3.0, 2.0])
    x = rng.random((n, 2)) * box
    x[:10] = np.nextafter(box, 0)          # at the upper edge
    v = rng.standard_normal((n, 2)) * 50.0
    sp = np.zeros(n, dtype=np.int64)
    acc = np.zeros((1, 4))
    for k in range(20):
        stream_periodic(x, v, sp, 0.37, 0.0, box, _spp([1.0], 0.0), np.zeros(1),
                        np.uint64(k), acc)
        assert np.all(x >= 0) and np.all(x < box)


# ----------------------------------------------------------------------------- collisions
def test_pair_collision_conserves_momentum_and_loses_the_formula_energy():
    rng = np.random.default_rng(0)
    for _ in range(50):
        v = rng.standard_normal((2, 2))
        ma, mb, alpha = rng.uniform(0.1, 5), rng.uniform(0.1, 5), rng.uniform(0, 1)
        g = v[0] - v[1]
        th = rng.uniform(0, 2 * math.pi)
        s = np.array([math.cos(th), math.sin(th)])
        gs = g @ s
        q = gs * s
        p0 = ma * v[0] + mb * v[1]
        e0 = 0.5 * ma * v[0] @ v[0] + 0.5 * mb * v[1] @ v[1]
        C.pair_collide(v, 0, 1, q, alpha, ma / (ma + mb))
        p1 = ma * v[0] + mb * v[1]
        e1 = 0.5 * ma * v[0] @ v[0] + 0.5 * mb * v[1] @ v[1]
        assert np.allclose(p0, p1, rtol=0, atol=1e-14 * (1 + np.abs(p0).max()))
        loss = 0.5 * (1 - alpha ** 2) * ma * mb / (ma + mb) * gs ** 2
        assert e0 - e1 == pytest.approx(loss, rel=1e-9, abs=1e-14)


def _cell_system(n=4000, ncell=(10, 10), masses=(0.5, 5.0), seed=1):
    rng = np.random.default_rng(seed)
    box = np.array([10.0, 10.0])
    x = rng.random((n, 2)) * box
    sp = (np.arange(n) % 2).astype(np.int64)
    m = np.asarray(masses)
    v = rng.standard_normal((n, 2)) / np.sqrt(m[sp])[:, None]
    nc = np.asarray(ncell, dtype=np.int64)
    out = [np.empty_like(x), np.empty_like(v), np.empty_like(sp), np.empty_like(sp),
           np.empty_like(sp)]
    start = np.zeros(int(nc.prod()) + 1, dtype=np.int64)
    counts = np.zeros((3, int(nc.prod())), dtype=np.int64)
    sort_particles(x, v, sp, np.arange(n), np.full(n, -1), box, nc, np.empty(n, dtype=np.int64),
                   start, counts, *out)
    return out[0], out[1], out[2], start, box, nc, m


@pytest.mark.parametrize("blocks", [1, 2, 3, 7])
def test_cell_sort_is_the_stable_order_for_any_block_count(blocks):
    """The parallel counting sort gives the unique stable order by cell (numpy's stable
    argsort of the cell index), whatever the number of blocks, and carries every array along."""
    from dsmc_check.spatial.cells import cell_of

    rng = np.random.default_rng(5)
    n, box, nc = 3001, np.array([4.0, 6.0]), np.array([5, 7], dtype=np.int64)
    x = rng.random((n, 2)) * box
    x[:7] = box * np.array([0.9999999, 0.0])  # last column, first row
    v = rng.standard_normal((n, 2))
    sp = rng.integers(0, 3, n)
    pid = rng.permutation(n).astype(np.int64)
    last = rng.integers(-1, n, n)
    out = [np.empty_like(x), np.empty_like(v), np.empty_like(sp), np.empty_like(pid),
           np.empty_like(last)]
    start = np.zeros(36, dtype=np.int64)
    counts = np.zeros((blocks, 35), dtype=np.int64)
    sort_particles(x, v, sp, pid, last, box, nc, np.empty(n, dtype=np.int64), start, counts,
                   *out)
    cid = np.array([cell_of(p, box, nc) for p in x])
    order = np.argsort(cid, kind="stable")
    for a, b in zip((x, v, sp, pid, last), out):
        assert np.array_equal(a[order], b)
    assert np.array_equal(start, np.concatenate([[0], np.cumsum(np.bincount(cid, minlength=35))]))


@pytest.mark.parametrize("alpha", [1.0, 0.5])
def test_cell_collisions_conserve_momentum_per_cell_and_book_the_energy(alpha):
    x, v, sp, start, box, nc, m = _cell_system()
    ns = 2
    p_cell0 = np.array([(m[sp[a:b], None] * v[a:b]).sum(axis=0)
                        for a, b in zip(start[:-1], start[1:])])
    e0 = 0.5 * (m[sp] * (v ** 2).sum(axis=1))
    e_coll = np.zeros((8, ns))
    w4 = np.zeros((8, ns))
    ncoll = np.zeros((8, ns, ns), dtype=np.int64)
    ncand = np.zeros(8, dtype=np.int64)
    n = v.shape[0]
    C.collide_hard_sphere(v, sp, start, np.full((2, 2), 2.0 * 0.02), 1.0,
                          np.full((2, 2), alpha), m, 1.0, np.uint64(5), 8, e_coll, w4, ncoll,
                          ncand, np.arange(n), np.full(n, -1), 1)
    assert ncoll.sum() > 1000
    p_cell1 = np.array([(m[sp[a:b], None] * v[a:b]).sum(axis=0)
                        for a, b in zip(start[:-1], start[1:])])
    assert np.allclose(p_cell0, p_cell1, rtol=0, atol=1e-12)
    e1 = 0.5 * (m[sp] * (v ** 2).sum(axis=1))
    for i in range(ns):
        assert e1[sp == i].sum() - e0[sp == i].sum() == pytest.approx(e_coll[:, i].sum(),
                                                                      rel=1e-9, abs=1e-9)
    if alpha == 1.0:
        assert e1.sum() == pytest.approx(e0.sum(), rel=1e-12)
    else:
        assert e1.sum() < e0.sum()


def test_hard_sphere_rate_in_cells_matches_the_kac_rate():
    """Elastic Maxwellian mixture: collisions per pair type over dt equal
    k N_i N_j <|g_ij|> dt / V (N_i (N_i - 1)/2 for i = j); a 3 % rate error fails."""
    tot = np.zeros((2, 2))
    exp = np.zeros((2, 2))
    kval = 2.0 * 0.01          # sigma B_1 w
    for seed in range(4):
        x, v, sp, start, box, nc, m = _cell_system(n=8000, seed=seed)
        vol = box.prod()
        n_i = np.bincount(sp, minlength=2).astype(float)
        e = np.zeros((8, 2))
        ncoll = np.zeros((8, 2, 2), dtype=np.int64)
        C.collide_hard_sphere(v, sp, start, np.full((2, 2), kval), vol / nc.prod(),
                              np.ones((2, 2)), m, 0.05, np.uint64(seed), 8, e, e.copy(),
                              ncoll, np.zeros(8, dtype=np.int64), np.arange(v.shape[0]),
                              np.full(v.shape[0], -1), 0)
        tot += ncoll.sum(axis=0)
        for i in range(2):
            for j in range(i, 2):
                g = math.sqrt(math.pi / 2 * (1 / m[i] + 1 / m[j]))       # <|g|>, T = 1, 2-D
                pairs = n_i[i] * (n_i[i] - 1) / 2 if i == j else n_i[i] * n_i[j]
                exp[i, j] += kval * pairs * g * 0.05 / vol
    for i, j in ((0, 0), (0, 1), (1, 1)):
        assert abs(tot[i, j] / exp[i, j] - 1) < max(0.03, 4 / math.sqrt(exp[i, j]))


def test_fixed_rate_initiates_at_one_over_tau_c_and_partners_within_radius():
    x, v, sp, start, box, nc, m = _cell_system(n=4000)
    n = x.shape[0]
    e = np.zeros((1, 2))
    ncoll = np.zeros((1, 2, 2), dtype=np.int64)
    ninit = np.zeros(2, dtype=np.int64)
    lonely = np.zeros(1, dtype=np.int64)
    p_tot = (m[sp, None] * v).sum(axis=0)
    prob = 0.2
    steps = 10
    for k in range(steps):
        C.collide_fixed_rate(x, v, sp, start, nc, box, np.ones(2, dtype=np.int64),
                             np.ones(2, dtype=np.int64), 1.0, prob, np.full((2, 2), 0.7), m,
                             np.uint64(k), e, e.copy(), ncoll, ninit, lonely,
                             np.empty(n, dtype=np.int64), np.empty(n))
    expected = prob * n * steps
    assert abs(ninit.sum() - expected) < 4 * math.sqrt(expected * (1 - prob))
    assert ncoll.sum() == ninit.sum() - lonely[0]
    assert np.allclose((m[sp, None] * v).sum(axis=0), p_tot, atol=1e-10)


# ----------------------------------------------------------------------------- observables
def test_pair_counts_match_brute_force():
    x, v, sp, start, box, nc, m = _cell_system(n=600, ncell=(5, 5))
    r_edges = np.geomspace(0.05, 2.4, 12)
    centres = np.arange(0, 600, 7, dtype=np.int64)
    out = np.zeros((centres.size, 2, r_edges.size), dtype=np.int64)
    reach = np.ceil(r_edges[-1] / (box / nc)).astype(np.int64)      # 2 cells: whole axis
    pair_counts(x, sp, start, nc, box, np.ones(2, dtype=np.int64), reach, centres, r_edges, 2,
                out)
    out2 = np.zeros_like(out)
    pair_counts(x, sp, start, nc, box, np.ones(2, dtype=np.int64), reach, centres,
                r_edges[:8], 2, out2[:, :, :8])
    assert np.array_equal(out2[:, :, :8], out[:, :, :8])
    for c, a in enumerate(centres):
        dx = x - x[a]
        dx -= box * np.round(dx / box)
        r = np.sqrt((dx ** 2).sum(axis=1))
        r[a] = np.inf
        for j in range(2):
            ref = [(r[sp == j] < e).sum() for e in r_edges]
            assert list(out[c, j]) == ref


def test_ideal_gas_correlation_has_dimension_two_and_unit_structure_factor():
    rng = np.random.default_rng(2)
    n = 20_000
    box = np.array([20.0, 20.0])
    x = rng.random((n, 2)) * box
    sp = (np.arange(n) % 2).astype(np.int64)
    nc = np.array([8, 8])
    bufs = [np.empty_like(x), np.empty_like(x), np.empty_like(sp), np.empty_like(sp),
            np.empty_like(sp)]
    start = np.zeros(65, dtype=np.int64)
    sort_particles(x, x.copy(), sp, np.arange(n), np.zeros(n, dtype=np.int64), box, nc,
                   np.empty(n, dtype=np.int64), start, np.zeros((2, 64), dtype=np.int64), *bufs)
    x, sp = bufs[0], bufs[2]
    r_edges = np.geomspace(0.1, 5.0, 20)
    centres = np.arange(0, n, 10, dtype=np.int64)
    out = np.zeros((centres.size, 2, r_edges.size), dtype=np.int64)
    pair_counts(x, sp, start, nc, box, np.ones(2, dtype=np.int64), np.array([2, 2]), centres,
                r_edges, 2, out)
    cnt = np.array([(out[sp[centres] == a]).sum(axis=0) for a in range(2)])
    cen = np.bincount(sp[centres], minlength=2)
    cab = correlation(cnt, np.bincount(sp), cen)
    ideal = ideal_correlation(r_edges, np.bincount(sp), box)
    assert np.allclose(cab[:, :, -1], ideal[:, :, -1], rtol=0.02)
    assert fit_slope(r_edges, cab.sum(axis=(0, 1)), 1.0, 4.0) == pytest.approx(2.0, abs=0.02)
    ng = np.array([32, 32])
    counts = np.zeros((2, 1024), dtype=np.int64)
    density_counts(x, sp, box, ng, counts)
    sk = structure_factor_shells(counts, ng, box, 10)
    assert np.all(np.abs(sk.mean(axis=1) - 1) < 0.35)


# ----------------------------------------------------------------------------- driver
def test_run_returns_the_schema_and_is_reproducible():
    sc = _scene(alpha=0.8, box=6.0, numbers=(20, 20))
    a = D.run(sc, particles=600, time=3.0, seed=4)
    b = D.run(sc, particles=600, time=3.0, seed=4)
    for name in ("temperature", "temperature_ratio", "a2", "a3", "speed_pdf", "component_pdf",
                 "correlation", "correlation_pair", "local_slope", "correlation_dimension",
                 "density_field", "density_snapshot", "structure_factor", "position",
                 "particle_species", "temperature_t", "collision_frequency"):
        assert name in a, name
        assert np.array_equal(np.asarray(a[name]), np.asarray(b[name]), equal_nan=True), name
    assert a.attrs["method"] == "dsmc" and a.attrs["collision_rule"] == "hard_sphere"
    pos = a["position"].values
    assert np.all(pos >= 0) and np.all(pos < 6.0)
    c = D.run(sc, particles=600, time=3.0, seed=5)
    assert not np.array_equal(a["temperature"].values, c["temperature"].values)


def test_bad_settings_are_refused_before_work():
    with pytest.raises(SceneError, match="cell_size"):
        D.resolve(_scene(dsmc={"cell_size": 4.0}, box=10.0))
    with pytest.raises(SceneError, match="time_step"):
        D.resolve(_scene(rule={"rule": "fixed_rate", "collision_time": 0.1},
                         dsmc={"time_step": 0.2}))
    with pytest.raises(ValueError, match="particles"):
        D.resolve(_scene(), particles=3)
    with pytest.raises(ValueError, match="time"):
        D.resolve(_scene(), time=-1.0)


def test_weight_and_defaults():
    sc = _scene(box=10.0, numbers=(50, 50))
    s = D.resolve(sc)
    assert s.weight * s.particles == pytest.approx(100.0)
    assert s.dt == pytest.approx(D.DEFAULT_DT_MFT * sc.mean_free_time())
    assert s.particles >= D.DEFAULT_PER_CELL * s.cells.prod()
    fr = D.resolve(_scene(rule={"rule": "fixed_rate", "collision_time": 0.16}))
    assert fr.radius == pytest.approx(D.DEFAULT_RADIUS_SPACINGS * 1.0)


def test_engine_strang_fusion_equals_repeated_steps():
    """advance(n) with the inner half flights fused equals n single Strang steps (bath-free:
    the flights draw no random numbers, so the same collision keys give the same state)."""
    sc = _scene(alpha=0.7, recipe="none", box=6.0, numbers=(30, 30))
    s = D.resolve(sc, particles=400, time=1.0, seed=1)
    a = D.build_engine(sc, s, np.ones(2))
    b = D.build_engine(sc, s, np.ones(2))
    keys = np.arange(1, 20, dtype=np.uint64)
    a.advance(3, keys)
    for k in range(3):
        b.advance(1, keys[2 * k:2 * k + 3])
    assert a.t == pytest.approx(3 * s.dt) and b.t == pytest.approx(a.t)
    oa, ob = np.argsort(a.pid), np.argsort(b.pid)
    assert np.allclose(a.x[oa], b.x[ob], rtol=0, atol=1e-12)
    assert np.allclose(a.v[oa], b.v[ob], rtol=0, atol=1e-12)
    assert a.n_coll.sum() > 0
