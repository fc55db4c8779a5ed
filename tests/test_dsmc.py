"""Tests of the homogeneous DSMC (dsmc_check).  Physics: docs/physics.md#collision-rule and docs/physics.md#heat-bath and docs/physics.md#observables and docs/physics.md#limits.

Fast tests use a few thousand particles and short times; statistical checks compare with the
run's own standard errors (4 sigma).  Expensive checks are marked ``slow``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check import homogeneous as H
from dsmc_check import kernels as K
from dsmc_check import statistics as st
from kinetic.dataset import STATUS_OK, open_dataset, write_dataset
from kinetic.scene import Scene, load_scene


def _two_species(alpha=0.5, m=(0.5, 5.0), recipe=2, rate=0.1, d=2, noise=None, tau_c=0.16):
    bath = {"recipe": recipe, "temperature": 1.0}
    if recipe in (1, 2):
        bath["rate"] = rate
    if noise is not None:
        bath["noise"] = list(noise)
    system = {"dimension": d}
    if tau_c is not None:
        system["collision_time"] = tau_c
    return Scene.from_dict({
        "name": "t", "system": system, "collisions": {"restitution": alpha}, "bath": bath,
        "species": [{"name": "a", "mass": m[0], "diameter": 1.0, "density": 0.5},
                    {"name": "b", "mass": m[1], "diameter": 1.0, "density": 0.5}]})


# ----------------------------------------------------------------------------- kernel level
@pytest.mark.parametrize("d", [2, 3])
def test_collision_conserves_momentum_and_loses_the_formula_energy(d):
    rng = np.random.default_rng(1)
    q = np.empty(d)
    for _ in range(500):
        ma, mb = rng.uniform(0.1, 10.0, 2)
        alpha = rng.uniform(0.05, 1.0)
        state = np.zeros((2, d + 1))
        state[:, :d] = rng.normal(size=(2, d)) * rng.uniform(0.1, 5.0)
        vel = state[:, :d]
        v0 = vel.copy()
        g = vel[0] - vel[1]
        gn = float(np.linalg.norm(g))
        K.impact_vector(g, gn, rng.random(), rng.random(), q)
        gs2 = float(q @ q)                      # q = (g.s) s  ->  |q|^2 = (g.s)^2
        assert float(g @ q) >= -1e-12 * gn * gn  # s.g >= 0 (approaching pair)
        mu = ma / (ma + mb)
        a0, a1, b0, b1 = K.collide(state, 0, 1, q, alpha, mu, 1.0 - mu)
        p0 = ma * v0[0] + mb * v0[1]
        p1 = ma * vel[0] + mb * vel[1]
        scale = (ma + mb) * np.abs(v0).max()
        assert np.allclose(p1, p0, rtol=0, atol=1e-13 * scale)
        de = 0.5 * ma * (a1 - a0) + 0.5 * mb * (b1 - b0)
        expected = -(1.0 - alpha ** 2) / 2.0 * ma * mb / (ma + mb) * gs2
        e0 = 0.5 * ma * (v0[0] @ v0[0]) + 0.5 * mb * (v0[1] @ v0[1])
        assert de == pytest.approx(expected, abs=1e-12 * e0)
        assert a0 == pytest.approx(v0[0] @ v0[0]) and a1 == pytest.approx(vel[0] @ vel[0])


@pytest.mark.parametrize("d,b3_over_b1", [(2, (4.0 / 3.0) / 2.0), (3, (math.pi / 2) / math.pi)])
def test_impact_direction_weight(d, b3_over_b1):
    """s drawn with weight Theta(s.g)(s.g): <(s.g)^2>/|g|^2 = B_3/B_1 (docs/physics.md#collision-integral)."""
    rng = np.random.default_rng(2)
    g = rng.normal(size=d)
    gn = float(np.linalg.norm(g))
    q = np.empty(d)
    n = 200_000
    u = rng.random((n, 2))
    acc = 0.0
    for k in range(n):
        K.impact_vector(g, gn, u[k, 0], u[k, 1], q)
        acc += q @ q
    mean = acc / n / gn ** 2
    # (s.g)^2/|g|^2 lies in [0, 1]: its standard deviation is below 0.5
    assert abs(mean - b3_over_b1) < 4 * 0.5 / math.sqrt(n)


def test_ou_advance_is_the_exact_propagator():
    n, d = 200_000, 2
    beta, tb, m, dt = 0.7, 1.3, 2.0, 0.4
    state = np.zeros((n, d + 1))
    state[:, :d] = 3.0
    rs = K.seed_state(np.random.SeedSequence(3))
    ki, wi, fi = K.ziggurat_tables()
    for a in range(n):
        K.ou_advance(state, a, dt, beta, tb / m, beta * tb / m, m, rs, ki, wi, fi)
    vel = state[:, :d]
    e = math.exp(-beta * dt)
    var = tb / m * (1 - e * e)
    assert abs(vel.mean() - 3.0 * e) < 4 * math.sqrt(var / (n * d))
    assert vel.var() == pytest.approx(var, rel=4 * math.sqrt(2.0 / (n * d)))
    assert np.all(state[:, d] == dt)


def _draw(fn, n, *args):
    rs = K.seed_state(np.random.SeedSequence(99))
    return np.array([fn(rs, *args) for _ in range(n)])


def test_in_kernel_random_numbers():
    """Ziggurat normals, uniforms and exponentials: moments, tails and KS distance."""
    from scipy import stats

    n = 400_000
    z = _draw(K.rng_normal, n, *K.ziggurat_tables())
    assert abs(z.mean()) < 4 / math.sqrt(n)
    assert abs(z.var() - 1) < 4 * math.sqrt(2 / n)
    assert abs(stats.kurtosis(z)) < 4 * math.sqrt(24 / n)
    for c in (2.0, 3.0, 3.6541528853610088, 4.0):     # incl. the ziggurat's base edge R
        p = 2 * stats.norm.sf(c)
        assert abs(np.mean(np.abs(z) > c) - p) < 5 * math.sqrt(p / n) + 1e-6, c
    assert stats.kstest(z, "norm").pvalue > 1e-4
    u = _draw(K.rng_uniform, n)
    assert u.min() >= 0 and u.max() < 1 and stats.kstest(u, "uniform").pvalue > 1e-4
    e = _draw(K.rng_exponential, n)
    assert stats.kstest(e, "expon").pvalue > 1e-4
    # reproducible from the seed
    assert np.array_equal(u, _draw(K.rng_uniform, n))


def test_register_rng_matches_array_rng_and_exact_integers():
    """The event loop's register-state generator gives the same sequence as rng_next /
    rng_normal, and Lemire's integers are uniform on [0, n) (chi^2 over the n cells)."""
    from numba import njit
    from scipy import stats

    tabs = K.ziggurat_tables()

    @njit
    def reg(rs, n, ki, wi, fi):
        s0, s1, s2, s3 = rs[0], rs[1], rs[2], rs[3]
        out = np.empty(2 * n)
        for k in range(n):
            r, s0, s1, s2, s3 = K._xo_next(s0, s1, s2, s3)
            out[2 * k] = float(r >> np.uint64(11))
            z, s0, s1, s2, s3 = K._xo_normal(s0, s1, s2, s3, ki, wi, fi)
            out[2 * k + 1] = z
        return out

    @njit
    def arr(rs, n, ki, wi, fi):
        out = np.empty(2 * n)
        for k in range(n):
            out[2 * k] = float(K.rng_next(rs) >> np.uint64(11))
            out[2 * k + 1] = K.rng_normal(rs, ki, wi, fi)
        return out

    n = 50_000
    x = reg(K.seed_state(np.random.SeedSequence(4)), n, *tabs)
    y = arr(K.seed_state(np.random.SeedSequence(4)), n, *tabs)
    assert np.array_equal(x, y)

    @njit
    def ints(rs, n, m):
        s0, s1, s2, s3 = rs[0], rs[1], rs[2], rs[3]
        out = np.empty(n, dtype=np.int64)
        for k in range(n):
            r, s0, s1, s2, s3 = K._xo_next(s0, s1, s2, s3)
            out[k], s0, s1, s2, s3 = K._xo_below(r >> np.uint64(32), m, s0, s1, s2, s3)
        return out

    for m in (1, 2, 7, 1000, 3_000_000_000):
        v = ints(K.seed_state(np.random.SeedSequence(m)), 200_000, m)
        assert v.min() >= 0 and v.max() < m
        if 1 < m <= 1000:
            counts = np.bincount(v, minlength=m)
            assert stats.chisquare(counts).pvalue > 1e-4, m
    v = ints(K.seed_state(np.random.SeedSequence(5)), 200_000, 3_000_000_000)
    assert stats.kstest(v / 3e9, "uniform").pvalue > 1e-4


def test_event_loop_conserves_momentum_without_bath():
    sc = _two_species(alpha=0.3, recipe="none", m=(1.0, 7.0))
    system = H.system_from_scene(sc, 400)
    rec = H.simulate(system, 2.0, 0.5, seed=5, t_init=np.array([1.0, 1.0]))
    v = rec["velocities"]
    m = np.repeat(system.masses, system.counts)[:, None]
    p = (m * v).sum(axis=0)
    assert np.all(np.abs(p) < 1e-11 * np.abs(m * v).sum())   # initial momentum is set to 0
    assert rec["n_coll"].sum() > 500
    # no bath: no energy from the bath, collisions only remove energy
    assert np.all(rec["e_bath"] == 0)
    assert rec["e_coll"].sum() < 0



@pytest.mark.parametrize("recipe,d", [("none", 2), (2, 2), ("none", 3)])
def test_collision_frequency_is_the_hard_sphere_rate(recipe, d):
    """Elastic mixture at equilibrium: accepted collisions of pair type p over time t must
    number ``K_p P_p <|g|> t`` (docs/physics.md#collision-integral), with ``<|g|> = s sqrt(2) G((d+1)/2) / G(d/2)``,
    ``s^2 = T_i/m_i + T_j/m_j``, T_i the run's time-averaged temperatures.  Checks the
    thinning (majorant, acceptance |g|/g_max), the pair counts and, without a bath, that the
    free-flight path uses the current velocities."""
    sc = _two_species(alpha=1.0, m=(1.0, 7.0), recipe=recipe, d=d)
    system = H.system_from_scene(sc, 2000)
    t_end = 60.0
    rec = H.simulate(system, t_end, 0.5, seed=11, t_init=np.array([1.0, 1.0]))
    temps = system.masses * rec["moments"][:, :, 0].mean(axis=0) / d
    s = np.sqrt(temps[system.pair_i] / system.masses[system.pair_i]
                + temps[system.pair_j] / system.masses[system.pair_j])
    mean_g = s * math.sqrt(2.0) * math.gamma((d + 1) / 2) / math.gamma(d / 2)
    expected = system.kpair * system.npairs * mean_g * t_end
    observed = rec["n_coll"].sum(axis=0)
    assert np.all(expected > 40_000)
    # Poisson scatter plus 0.3 % for the finite-N temperature fluctuations (a rate 3 % off
    # fails by more than 5 sigma)
    assert np.all(np.abs(observed - expected) < 4 * np.sqrt(expected) + 3e-3 * expected), (
        observed, expected)


# ----------------------------------------------------------------------------- statistics
def test_autocorrelation_time_of_ar1():
    rng = np.random.default_rng(4)
    rho, n = 0.8, 200_000
    x = np.empty(n)
    x[0] = 0
    e = rng.normal(size=n)
    for k in range(1, n):
        x[k] = rho * x[k - 1] + e[k]
    tau = st.integrated_autocorrelation_time(x)
    assert tau == pytest.approx(0.5 * (1 + rho) / (1 - rho), rel=0.08)
    assert st.integrated_autocorrelation_time(rng.normal(size=10_000)) == pytest.approx(0.5,
                                                                                         abs=0.1)


def test_mser_finds_a_transient():
    rng = np.random.default_rng(5)
    x = rng.normal(size=2000) * 0.1
    x[:300] += np.linspace(5.0, 0.0, 300)
    k, ok = st.mser_truncation(x)
    assert ok and 150 <= k <= 400
    k, ok = st.mser_truncation(np.linspace(0, 1, 1000))   # never settles
    assert not ok


# ----------------------------------------------------------------------------- physics
def test_elastic_mass_ratio_10_gives_maxwellians_at_bath_temperature():
    """alpha = 1, m = 1 and 10, recipe 2: T_i = T_b and a2 = 0 within the error bars."""
    sc = load_scene("elastic_mass10")
    ds = H.run(sc, particles=4000, time=200 * sc.mean_free_time() * 10, seed=11, progress=False)
    t, te = ds["temperature"].values, ds["temperature_stderr"].values
    a2, a2e = ds["a2"].values, ds["a2_stderr"].values
    assert np.all(np.isfinite(te)) and np.all(te > 0)
    assert np.all(np.abs(t - 1.0) < 4 * te + 1e-3), (t, te)
    assert np.all(np.abs(a2) < 4 * a2e + 2e-3), (a2, a2e)
    # elastic: the species exchange energy (zero on average), the total is conserved exactly
    z, ze = ds["cooling_rate"].values, ds["cooling_rate_stderr"].values
    assert np.all(np.abs(z) < 4 * ze), (z, ze)
    zt = z * t * ds["concentration"].values
    assert abs(zt.sum()) < 1e-9 * np.abs(zt).sum()


def test_energy_balance_cooling_equals_bath_injection():
    """Steady state: zeta_i T_i = 2 m_i D_i - 2 beta_i T_i (docs/physics.md#observables), per species, and the
    energy the bath injects (measured from the OU updates) equals the collisional loss."""
    sc = load_scene("paper_default")
    ds = H.run(sc, particles=4000, time=600 * sc.mean_free_time(), seed=12, progress=False)
    res, rese = ds["energy_residual"].values, ds["energy_residual_stderr"].values
    assert np.all(np.abs(res) < 4 * rese + 1e-3), (res, rese)
    d = sc.dimension
    zt = ds["cooling_rate"].values * ds["temperature"].values
    inj = ds["bath_power"].values                      # per particle = (d/2) zeta_i T_i
    inje = ds["bath_power_stderr"].values
    assert np.all(np.abs(inj - 0.5 * d * zt) < 4 * inje + 1e-3 * inj), (inj, zt)


def test_identical_species_have_equal_temperatures():
    sc = _two_species(alpha=0.6, m=(1.0, 1.0))
    ds = H.run(sc, particles=4000, time=400 * 0.16, seed=13, progress=False)
    r, re = float(ds["temperature_ratio"]), float(ds["temperature_ratio_stderr"])
    assert abs(r - 1.0) < 4 * re, (r, re)


def test_runs_3d_white_noise_three_species_and_no_bath():
    for name in ("spheres_3d", "one_species_white_noise", "three_species"):
        sc = load_scene(name)
        ds = H.run(sc, particles=600, time=40 * sc.mean_free_time(), seed=1, progress=False)
        assert np.all(np.isfinite(ds["temperature"].values)), name
        assert ds["speed_counts"].values.sum() > 0
        if sc.n_species == 1:
            assert np.isnan(float(ds["temperature_ratio"]))
    ds = H.run(_two_species(recipe="none", alpha=0.9), particles=500, time=2.0, seed=1,
               progress=False)
    t = ds["temperature_t"].values
    assert t[-1].sum() < t[0].sum()          # freely cooling
    assert "freely cooling" in ds.attrs["message"]


def test_histograms_are_normalised():
    sc = load_scene("elastic_mass10")
    ds = H.run(sc, particles=4000, time=400 * sc.mean_free_time(), seed=3, progress=False)
    dc = np.diff(ds["c_bin_bounds"].values, axis=1)[:, 0]
    dw = np.diff(ds["w_bin_bounds"].values, axis=1)[:, 0]
    assert np.allclose((ds["speed_pdf"] * dc).sum("c_bin"), 1.0, atol=1e-4)
    assert np.allclose((ds["component_pdf"] * dw).sum("w_bin"), 1.0, atol=1e-4)
    # Maxwellian in 2-D: pdf of c is 2 c exp(-c^2)
    c = ds["c_bin"].values
    pdf = ds["speed_pdf"].values[0]
    sel = c < 2.0
    assert np.allclose(pdf[sel], 2 * c[sel] * np.exp(-c[sel] ** 2), atol=0.02)


def test_reproducible_for_a_seed():
    sc = load_scene("paper_default")
    kw = dict(particles=1000, time=20 * sc.mean_free_time(), progress=False)
    a = H.run(sc, seed=7, **kw)
    b = H.run(sc, seed=7, **kw)
    c = H.run(sc, seed=8, **kw)
    assert np.array_equal(a["temperature_t"].values, b["temperature_t"].values)
    assert np.array_equal(a["speed_counts"].values, b["speed_counts"].values)
    assert int(a["collisions"]) == int(b["collisions"])
    assert not np.array_equal(a["temperature_t"].values, c["temperature_t"].values)
    assert a.attrs["seed"] == 7


def test_keyboard_interrupt_stops_cleanly(monkeypatch):
    calls = {"n": 0}
    real = K.synchronize

    def flaky(*args):
        calls["n"] += 1
        if calls["n"] == 30:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(K, "synchronize", flaky)
    sc = load_scene("paper_default")
    ds = H.run(sc, particles=500, time=200 * sc.mean_free_time(), seed=1, progress=False)
    assert int(ds["status"]) == 1
    assert "interrupted" in ds.attrs["message"]
    assert ds.sizes["t"] == 29 and ds.attrs["interrupted"] == 1


def test_cli_writes_the_schema(tmp_path, capsys):
    from dsmc_check.cli import main

    out = tmp_path / "o.nc"
    rc = main(["run", "elastic_mass10", "-o", str(out), "--particles", "400", "--time", "10",
               "--seed", "2", "--no-progress"])
    ds = open_dataset(out)
    assert rc == (0 if int(ds["status"]) == 0 else 1)  # a short run: status 1, exit 1
    for v in ("temperature", "temperature_ratio", "a2", "a3", "cooling_rate", "status",
              "wall_time", "temperature_stderr", "a2_stderr", "speed_pdf", "component_pdf",
              "speed_counts", "component_counts", "temperature_t"):
        assert v in ds, v
    assert ds.attrs["method"] == "dsmc" and ds.attrs["seed"] == 2
    assert main(["run", "no_such_scene"]) == 2
    assert main(["run", "--particles", "1"]) == 2
    assert "error:" in capsys.readouterr().err


def test_python_m_entry_point():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "dsmc_check", "run", "elastic_mass10",
                        "--particles", "200", "--time", "2", "--no-progress"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stderr  # time 2 is far too short: status 1 (not converged)
    assert "T_1/T_2" in r.stdout and "status: 1" in r.stdout


# ----------------------------------------------------------------------------- slow
@pytest.mark.slow
def test_matches_closure_temperature_ratio_on_default_scene():
    from kinetic.closure import closure_temperatures

    sc = load_scene("paper_default")
    ds = H.run(sc, particles=20_000, time=1000 * sc.mean_free_time(), seed=21, progress=False)
    r = float(ds["temperature_ratio"])
    rc = float(closure_temperatures(sc).temperature_ratio)
    assert abs(r / rc - 1) < 0.03, (r, rc)


@pytest.mark.slow
def test_seed_scatter_matches_reported_errors():
    """20 independent short runs: the spread of T_1/T_2 over seeds agrees with the mean
    reported standard error within a factor 1.5."""
    sc = load_scene("paper_default")
    r, e = [], []
    for s in range(20):
        ds = H.run(sc, particles=2000, time=600 * sc.mean_free_time(), seed=100 + s,
                   progress=False)
        r.append(float(ds["temperature_ratio"]))
        e.append(float(ds["temperature_ratio_stderr"]))
    spread = float(np.std(r, ddof=1))
    mean_err = float(np.mean(e))
    assert 1 / 1.5 < spread / mean_err < 1.5, (spread, mean_err)


@pytest.mark.slow
def test_elastic_3d_maxwellians():
    sc = load_scene("spheres_3d").with_field("collisions.restitution", 1.0)
    ds = H.run(sc, particles=4000, time=400 * sc.mean_free_time(), seed=3, progress=False)
    assert np.all(np.abs(ds["temperature"].values - 1) < 4 * ds["temperature_stderr"].values
                  + 1e-3)
    assert np.all(np.abs(ds["a2"].values) < 4 * ds["a2_stderr"].values + 2e-3)
