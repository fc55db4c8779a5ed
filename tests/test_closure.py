"""Maxwellian closure (docs/physics.md#closure): limits, trends, residuals, an independent Monte Carlo
quadrature of the cooling rate, robustness at the extremes and speed of the batch path."""
import math
import time

import numpy as np
import pytest

from kinetic.closure import (NoSteadyState, closure_temperatures, closure_temperatures_batch,
                             cooling_terms)
from kinetic.closure_output import closure_dataset, closure_table
from kinetic.scene import Scene, SceneError, builtin_scenes, load_scene


def mixture(masses=(0.5, 5.0), alpha=0.5, recipe=2, rate=0.1, Tb=1.0, dim=2, densities=None,
            diameters=None, noise=1.0):
    S = len(masses)
    densities = densities or [0.5] * S
    diameters = diameters or [1.0] * S
    bath = {"recipe": recipe, "temperature": Tb}
    if str(recipe) in ("1", "2"):
        bath["rate"] = rate
    if recipe == "white_noise":
        bath["noise"] = noise
    return Scene.from_dict({
        "system": {"dimension": dim},
        "species": [{"name": f"s{i}", "mass": masses[i], "diameter": diameters[i],
                     "density": densities[i]} for i in range(S)],
        "collisions": {"restitution": alpha}, "bath": bath})


def plain_zeta_T(scene, T):
    """docs/physics.md#closure written out term by term with loops (reference for the vectorised code)."""
    d, m, n, a, sig = scene.dimension, scene.masses, scene.densities, scene.restitution, scene.sigma
    C = 4 * math.pi ** ((d - 1) / 2) / (d * math.gamma(d / 2))
    out = []
    for i in range(scene.n_species):
        tot = 0.0
        for j in range(scene.n_species):
            mu_ji = m[j] / (m[i] + m[j])
            tot += (n[j] * mu_ji * sig[i, j] ** (d - 1) * math.sqrt(2 * T[i] / m[i] + 2 * T[j] / m[j])
                    * (1 + a[i, j]) * (T[i] - mu_ji * (1 + a[i, j]) / 2 * (T[i] + m[i] * T[j] / m[j])))
        out.append(C * tot)
    return np.array(out)


@pytest.mark.parametrize("recipe", [1, 2])
@pytest.mark.parametrize("dim", [2, 3])
def test_elastic_limit_equipartition(recipe, dim):
    rng = np.random.default_rng(recipe * 10 + dim)
    for S in (1, 2, 3, 4):
        masses = list(10 ** rng.uniform(-2, 2, S))
        s = mixture(masses, alpha=1.0, recipe=recipe, Tb=2.5, dim=dim,
                    densities=list(rng.uniform(0.01, 1, S)), diameters=list(rng.uniform(0.5, 2, S)))
        r = closure_temperatures(s)
        assert r.converged, r.message
        np.testing.assert_allclose(r.temperature, 2.5, rtol=1e-12)


def test_identical_species_equal_temperatures():
    for recipe in (1, 2):
        for alpha in (0.1, 0.5, 0.9):
            two = mixture((2.0, 2.0), alpha=alpha, recipe=recipe, densities=[0.3, 0.7])
            one = mixture((2.0,), alpha=alpha, recipe=recipe, densities=[1.0])
            r2, r1 = closure_temperatures(two), closure_temperatures(one)
            assert r2.temperature[0] == pytest.approx(r2.temperature[1], rel=1e-12)
            assert r2.temperature[0] == pytest.approx(r1.temperature[0], rel=1e-12)
            assert r2.temperature_ratio == pytest.approx(1.0, rel=1e-12)
            assert math.isnan(r1.temperature_ratio)


def test_recipes_give_opposite_mass_trends():
    """Paper Figs. 1-2: T1/T2 increases with m1/m2 for recipe 2 and decreases for recipe 1."""
    ratios = [0.1, 0.2, 0.5, 0.8]
    alphas = [0.2, 0.5, 0.8, 0.95]
    r2 = closure_table(mixture(recipe=2, rate=0.1), ratios, alphas)
    r1 = closure_table(mixture(recipe=1, rate=0.1), ratios, alphas)
    assert np.all(np.diff(r2, axis=0) > 0)
    assert np.all(np.diff(r1, axis=0) < 0)
    assert np.all(r2 < 1) and np.all(r1 > 1)
    # and T1/T2 -> 1 as alpha -> 1 for both
    assert np.all(np.diff(np.abs(np.log(r2)), axis=1) < 0)
    assert np.all(np.diff(np.abs(np.log(r1)), axis=1) < 0)


DRIVEN = sorted(n for n in builtin_scenes() if load_scene(n).bath.recipe != "none")


@pytest.mark.parametrize("name", DRIVEN)
def test_residual_at_round_off(name):
    s = load_scene(name)
    if s.bath.recipe == "none":
        pytest.skip("no bath: the closure has no steady state (walled scenes are driven by a wall)")
    r = closure_temperatures(s)
    assert r.converged, r.message
    assert np.max(np.abs(r.residual)) < 1e-13
    # independent evaluation of the energy balance with the loop implementation
    Q = plain_zeta_T(s, r.temperature)
    lhs = 2 * s.masses * s.diffusion - 2 * s.friction * r.temperature
    scale = np.abs(lhs) + np.abs(Q) + 2 * s.friction * r.temperature + 1e-300
    assert np.max(np.abs(lhs - Q) / scale) < 1e-12
    assert np.all(np.abs(r.cooling_rate * r.temperature - Q) <= 1e-12 * scale)


def test_cooling_terms_match_plain_formula_off_solution():
    rng = np.random.default_rng(5)
    for dim in (2, 3):
        s = mixture((0.3, 1.0, 7.0), dim=dim, densities=[0.2, 0.5, 0.1], diameters=[1, 1.5, 2.2])
        a = rng.uniform(0.1, 1, (3, 3))
        s = s.with_field("alpha", ((a + a.T) / 2).tolist())
        T = rng.uniform(0.1, 3, 3)
        np.testing.assert_allclose(cooling_terms(s, T), plain_zeta_T(s, T), rtol=1e-13)


def mc_zeta_T(scene, T, N=400_000, seed=0):
    """Independent Monte Carlo of the weak-form energy moment (docs/physics.md#collision-integral and docs/physics.md#observables):
    zeta_i T_i = -(1/d) sum_j sigma_ij^(d-1) n_j E_{v1~M_i, v2~M_j}[ int ds Theta(s.g)(s.g) m_i
    (|v1'|^2 - |v1|^2) ], v1' = v1 - (1 + alpha) mu_ji (g.s) s; s uniform on the unit sphere."""
    rng = np.random.default_rng(seed)
    d, m, n, a, sig = scene.dimension, scene.masses, scene.densities, scene.restitution, scene.sigma
    area = 2 * math.pi ** (d / 2) / math.gamma(d / 2)
    est, err = np.zeros(scene.n_species), np.zeros(scene.n_species)
    for i in range(scene.n_species):
        for j in range(scene.n_species):
            v1 = rng.normal(0, math.sqrt(T[i] / m[i]), (N, d))
            v2 = rng.normal(0, math.sqrt(T[j] / m[j]), (N, d))
            s = rng.normal(size=(N, d))
            s /= np.linalg.norm(s, axis=1, keepdims=True)
            gs = np.einsum("nk,nk->n", v1 - v2, s)
            mu_ji = m[j] / (m[i] + m[j])
            v1p = v1 - ((1 + a[i, j]) * mu_ji * gs)[:, None] * s
            w = area * np.where(gs > 0, gs, 0.0) * m[i] * (np.sum(v1p ** 2, 1) - np.sum(v1 ** 2, 1))
            f = -sig[i, j] ** (d - 1) * n[j] / d
            est[i] += f * w.mean()
            err[i] = math.hypot(err[i], f * w.std() / math.sqrt(N))
    return est, err


@pytest.mark.parametrize("dim", [2, 3])
def test_cooling_rate_against_monte_carlo_quadrature(dim):
    s = mixture((0.5, 3.0), dim=dim, densities=[0.4, 0.7], diameters=[1.0, 1.8])
    s = s.with_field("alpha", [[0.3, 0.6], [0.6, 0.9]])
    for k, T in enumerate([np.array([0.4, 2.0]), np.array([1.5, 0.2])]):
        formula = cooling_terms(s, T)
        mc, err = mc_zeta_T(s, T, seed=10 * dim + k)
        assert np.all(np.abs(formula - mc) < 5 * err + 1e-12), (formula, mc, err)
        assert np.all(np.abs(formula - mc) < 0.02 * np.abs(formula) + 5 * err)


def test_white_noise_one_species_closed_form():
    for dim in (2, 3):
        for alpha in (0.2, 0.8, 0.99):
            s = Scene.from_dict({"system": {"dimension": dim},
                                 "species": [{"mass": 2.0, "diameter": 1.3, "density": 0.4}],
                                 "collisions": {"restitution": alpha},
                                 "bath": {"recipe": "white_noise", "noise": 3.0}})
            r = closure_temperatures(s)
            C = 4 * math.pi ** ((dim - 1) / 2) / (dim * math.gamma(dim / 2))
            # m xi^2 = C n sigma^(d-1) (1 - alpha^2)/2 T^(3/2) / sqrt(m)
            T = (2.0 * 3.0 * math.sqrt(2.0) * 2 / (C * 0.4 * 1.3 ** (dim - 1) * (1 - alpha ** 2))) ** (2 / 3)
            assert r.temperature[0] == pytest.approx(T, rel=1e-12)


def test_no_steady_state_is_reported():
    s = mixture(recipe="none")
    with pytest.raises(NoSteadyState, match="bath.recipe") as exc:
        closure_temperatures(s)
    assert isinstance(exc.value, SceneError)
    w = mixture(alpha=1.0, recipe="white_noise", noise=[1.0, 2.0])
    with pytest.raises(NoSteadyState, match="restitution"):
        closure_temperatures(w)


def test_strong_and_weak_bath():
    strong = closure_temperatures(mixture(rate=1e4))
    np.testing.assert_allclose(strong.temperature, 1.0, rtol=1e-2)
    assert strong.converged
    ratios = []
    for rate in (1e-6, 1e-5, 1e-4):
        r = closure_temperatures(mixture(rate=rate))
        assert r.converged, r.message
        assert np.all(r.temperature < 0.05)
        ratios.append(r.temperature_ratio)
    assert np.all(np.isfinite(ratios))


@pytest.mark.parametrize("recipe", [1, 2, "white_noise"])
def test_robust_at_the_extremes(recipe):
    n_bad = 0
    for alpha in (0.01, 0.5, 1.0):
        for mr in (1e-4, 1.0, 1e4):
            for x in (1e-6, 0.5, 1 - 1e-6):
                for rate in (1e-6, 1e4):
                    for dim in (2, 3):
                        if recipe == "white_noise" and alpha == 1.0:
                            continue
                        s = mixture((1.0, 1.0 / mr), alpha=alpha, recipe=recipe, rate=rate,
                                    dim=dim, densities=[x, 1 - x], noise=[rate, 1.0])
                        r = closure_temperatures(s)
                        ok = r.converged and np.max(np.abs(r.residual)) < 1e-10 and \
                            np.all(np.isfinite(r.temperature) & (r.temperature > 0))
                        n_bad += not ok
    assert n_bad == 0


def test_batch_matches_scalar_and_is_fast():
    rng = np.random.default_rng(11)
    P = 10_000
    m = np.column_stack([np.full(P, 0.5), 0.5 / rng.uniform(0.05, 1, P)])
    alpha = rng.uniform(0.05, 1.0, P)
    beta = np.full((P, 2), 0.1)
    args = (m, 1.0, 0.5, alpha, beta, beta * 1.0 / m)
    closure_temperatures_batch(*(x[:10] if isinstance(x, np.ndarray) else x for x in args), 2)
    t0 = time.perf_counter()
    res = closure_temperatures_batch(*args, 2)
    wall = time.perf_counter() - t0
    assert res.converged.all()
    assert wall < 1.0, f"10^4 closure points took {wall:.2f} s"
    for k in rng.choice(P, 5, replace=False):
        s = mixture(tuple(m[k]), alpha=float(alpha[k]))
        np.testing.assert_allclose(res.temperature[k], closure_temperatures(s).temperature,
                                   rtol=1e-11)


def test_three_species_general_matrix():
    s = load_scene("three_species").with_field(
        "alpha", [[0.3, 0.5, 0.7], [0.5, 0.9, 0.6], [0.7, 0.6, 0.8]])
    r = closure_temperatures(s)
    assert r.converged and np.max(np.abs(r.residual)) < 1e-13
    lhs = 2 * s.friction * (s.bath_temperature - r.temperature)
    np.testing.assert_allclose(lhs, plain_zeta_T(s, r.temperature), rtol=1e-10, atol=1e-14)


def test_closure_dataset_schema():
    s = mixture(Tb=2.0)
    ds = closure_dataset(s)
    assert ds.attrs["method"] == "closure"
    r = closure_temperatures(s)
    np.testing.assert_allclose(ds["temperature"].values, r.temperature / 2.0)
    assert ds["temperature"].attrs["reference"] == "bath temperature T_b"
    for name in ("temperature", "temperature_ratio", "a2", "a3", "cooling_rate", "status",
                 "wall_time"):
        assert name in ds and ds[name].attrs["long_name"] and "units" in ds[name].attrs
    assert int(ds["status"]) == 0
    assert list(ds["species"].values) == ["s0", "s1"]
    assert float(ds["temperature_ratio"]) == pytest.approx(r.temperature_ratio)
