"""Physics checks of the grid solver (docs/physics.md#closure and docs/physics.md#limits and docs/physics.md#exact-identities and docs/physics.md#tails).

Fast (default run): elastic limit (d = 2, 3), closure reproduced by the discrete operator with
Maxwellians inserted, exact steady-state identities at the standard preset, tails, one species
with white noise against van Noije-Ernst, identical species, three species, recipe 1 vs recipe 2
trends. Slow (``pytest -m slow``): convergence standard -> fine, identities under refinement,
tail exponent convergence, 3-D closure check, the alpha = 0.2 scene, three species at standard.
Tolerances are the accuracy goals of the solver, not fitted to one run.
"""
import json

import numpy as np
import pytest
from scipy.optimize import fsolve

from kinetic import diagnostics as dg
from kinetic.closure import closure_temperatures, cooling_terms
from kinetic.dataset import TAIL_C
from kinetic.grid.radial import RadialGrid
from kinetic.operators.collision import CollisionOperator, Resolution
from kinetic.scene import Scene, load_scene
from kinetic.methods.grid import solve

pytestmark = pytest.mark.physics

# a fixed quadrature (independent of the presets, which the lead tunes)
QUAD = Resolution(partner=4, partner_range=7.0, angles=12, impact=6, azimuths=8)
COARSE = dict(partner=3, angles=8, impact=3, azimuths=4)


def vne_white_noise(alpha, d):
    """First-Sonine a2 of one species with white noise (docs/physics.md#limits and docs/physics.md#tails)."""
    return (16 * (1 - alpha) * (1 - 2 * alpha ** 2)
            / (73 + 56 * d - 24 * d * alpha - 105 * alpha + 30 * (1 - alpha) * alpha ** 2))


def scene_from(species, alpha=0.5, recipe=2, d=2, rate=0.1):
    return Scene.from_dict({
        "name": "test", "system": {"dimension": d}, "collisions": {"restitution": alpha},
        "bath": {"recipe": recipe, "rate": rate, "temperature": 1.0},
        "species": [{"name": f"s{k}", "mass": m, "diameter": 1.0, "density": n}
                    for k, (m, n) in enumerate(species)]})


def check_ok(ds):
    assert int(ds.status) == 0, ds.attrs["message"]
    assert np.all(np.isfinite(ds.f.values)) and np.all(ds.f.values > 0)
    assert np.abs(ds.mass_residual.values).max() < 1e-12


@pytest.fixture(scope="module")
def standard():
    ds = solve(load_scene("paper_default"), preset="standard")
    check_ok(ds)
    return ds


# ------------------------------------------------------------------ elastic limit
@pytest.mark.parametrize("d", [2, 3])
def test_elastic_limit_mass10(d):
    """alpha = 1, masses 1 and 10, recipe 2: Maxwellians at T_b (T_i = 1, a2 = 0 to 1e-6)."""
    scene = load_scene("elastic_mass10").with_field("system.dimension", d)
    assert scene.dimension == d and scene.bath.recipe == "2"
    assert scene.masses[1] / scene.masses[0] == 10.0 and np.all(scene.restitution == 1.0)
    ds = solve(scene, preset="standard")
    check_ok(ds)
    assert np.abs(ds.temperature.values - 1.0).max() < 1e-6
    assert abs(float(ds.temperature_ratio) - 1.0) < 1e-6
    assert np.abs(ds.a2.values).max() < 1e-6
    assert np.abs(ds.a3.values).max() < 1e-6
    # the tail is the bath Gaussian: local exponent 2
    b = ds.tail_exponent.values[:, list(TAIL_C).index(5)]
    assert np.abs(b - 2.0).max() < 1e-4


# ------------------------------------------------------------------ closure reproduction
def _maxwellian_energy_terms(scene, N=48, res=QUAD):
    """Grids scaled to the closure temperatures and a function T -> discrete zeta_i T_i of
    Maxwellians at T: -(1/(d n_i)) sum_a W_a m_i v_a^2 Q_i(v_a) (strong-form operator)."""
    d = scene.dimension
    Tc = closure_temperatures(scene).temperature
    grids = [RadialGrid(d, N, float(np.sqrt(2 * T / m)), 8.0) for T, m in zip(Tc, scene.masses)]
    op = CollisionOperator(scene, grids, res)

    def maxwellians(T):
        return [g.maxwellian_log(n, m, Ti) for g, n, m, Ti in
                zip(grids, scene.densities, scene.masses, T)]

    def zeta_T(T):
        Q, _, _ = op.evaluate(maxwellians(T))
        return np.array([-(g.weights @ (m * g.nodes ** 2 * q)) / (d * n)
                         for g, q, m, n in zip(grids, Q, scene.masses, scene.densities)])

    return Tc, grids, maxwellians, zeta_T


def _closure_reproduction(scene):
    Tc, grids, maxwellians, zeta_T = _maxwellian_energy_terms(scene)
    exact = cooling_terms(scene, Tc)
    strong = zeta_T(Tc)
    assert np.abs(strong / exact - 1.0).max() < 1e-4, strong / exact - 1
    # the independent weak-form quadrature of the diagnostics agrees too
    coll = dg.collisional_moments(scene, grids, maxwellians(Tc), QUAD)
    weak = -scene.masses * coll[:, 0] / (scene.dimension * scene.densities)
    assert np.abs(weak / exact - 1.0).max() < 1e-4, weak / exact - 1
    # the temperatures zeroing the Maxwellian-restricted energy balance
    # zeta_i T_i = 2 beta_i (T_b - T_i) reproduce the closure
    beta, Tb = scene.friction, scene.bath_temperature

    def balance(lt):
        T = np.exp(lt)
        return (zeta_T(T) - 2 * beta * (Tb - T)) / (2 * beta * Tb)

    lt, info, ier, msg = fsolve(balance, np.log(Tc), xtol=1e-12, full_output=True)
    assert ier == 1, msg
    T = np.exp(lt)
    assert np.abs(T / Tc - 1.0).max() < 1e-4, T / Tc - 1
    assert abs((T[0] / T[1]) / (Tc[0] / Tc[1]) - 1.0) < 1e-4
    return strong / exact - 1, weak / exact - 1, T / Tc - 1


def test_closure_reproduced_paper_default():
    _closure_reproduction(load_scene("paper_default"))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["spheres_3d", "inelastic_alpha02_mass10"])
def test_closure_reproduced_other_scenes(name):
    _closure_reproduction(load_scene(name))


def test_closure_check_can_fail():
    """The energy moment is sensitive: a 1% error in one temperature is seen at > 1e-3."""
    scene = load_scene("paper_default")
    Tc, _, _, zeta_T = _maxwellian_energy_terms(scene, N=24)
    exact = cooling_terms(scene, Tc)
    assert np.abs(zeta_T(Tc * np.array([1.01, 1.0])) / exact - 1).max() > 1e-3


# ------------------------------------------------------------------ exact identities, tails
def test_steady_identities_standard(standard):
    """docs/physics.md#exact-identities: both exact balances hold at the standard preset."""
    assert np.abs(standard.energy_residual.values).max() < 1e-3
    assert np.abs(standard.fourth_moment_residual.values).max() < 1e-3
    # cooling rate is consistent with the energy balance 2 beta (T_b - T_i) = zeta_i T_i
    scene = load_scene("paper_default")
    T = standard.temperature.values
    zeta = standard.cooling_rate.values
    assert np.allclose(zeta * T, 2 * scene.friction * (1.0 - T), rtol=1e-3)


def test_tails_standard(standard):
    """f resolved down to f/f(0) <= 1e-20 on the grid; the tail between Gaussian and
    white-noise shapes at c = 5."""
    f = standard.f.values
    assert np.all(f[:, -1] / f[:, 0] <= 1e-20)
    phi_end = -np.log(f[:, -1] / f[:, 0])
    assert np.all(phi_end >= np.log(1e20))
    ts = standard.tail_speed.values
    assert np.all(np.isfinite(ts)) and np.all((ts > 4.0) & (ts < 8.0))
    b5 = standard.tail_exponent.values[:, list(TAIL_C).index(5)]
    assert np.all((b5 > 1.4) & (b5 < 2.0)), b5
    phi = standard.phi.values[:, :5]                       # c = 1..5, inside every grid
    assert np.all(np.isfinite(phi)) and np.all(np.diff(phi, axis=1) > 0)


# ------------------------------------------------------------------ one species, white noise
@pytest.mark.parametrize("d", [2, 3])
def test_white_noise_sonine(d):
    """a2 within 25% of van Noije-Ernst at alpha = 0.8 and the sign change across
    alpha = 1/sqrt(2) (negative above, positive below)."""
    base = load_scene("one_species_white_noise")
    out = {}
    for alpha in (0.8, 0.6):
        scene = base.with_fields({"collisions.restitution": alpha, "system.dimension": d})
        ds = solve(scene, preset="draft")
        check_ok(ds)
        assert np.abs(ds.energy_residual.values).max() < 1e-3
        out[alpha] = float(ds.a2[0])
    ref = vne_white_noise(0.8, d)
    assert ref < 0
    assert abs(out[0.8] / ref - 1.0) < 0.25, (out[0.8], ref)
    assert out[0.8] < 0 < out[0.6]
    assert abs(out[0.6] / vne_white_noise(0.6, d) - 1.0) < 0.25


# ------------------------------------------------------------------ identical / several species
def test_identical_species_split():
    """Splitting one species into two identical ones changes nothing."""
    over = dict(preset="draft", points=16, **COARSE)
    one = solve(scene_from([(1.0, 0.5)]), **over)
    two = solve(scene_from([(1.0, 0.25), (1.0, 0.25)]), **over)
    check_ok(one)
    check_ok(two)
    T1, T2 = two.temperature.values
    assert abs(T1 / T2 - 1.0) < 1e-9
    assert abs(float(two.temperature_ratio) - 1.0) < 1e-9
    assert abs(two.a2.values[0] - two.a2.values[1]) < 1e-9
    assert abs(T1 / float(one.temperature[0]) - 1.0) < 1e-7
    assert abs(two.a2.values[0] - float(one.a2[0])) < 1e-7
    assert float(one.a2[0]) > 1e-3          # inelastic: a genuinely non-Gaussian state


def test_three_species_converges():
    scene = load_scene("three_species")
    ds = solve(scene, preset="draft", points=16, **COARSE)
    check_ok(ds)
    T = ds.temperature.values
    assert T.shape == (3,) and np.all(np.diff(T) > 0)       # light < medium < heavy
    Tc = closure_temperatures(scene).temperature
    assert np.abs(T / Tc - 1).max() < 0.05
    assert np.abs(ds.energy_residual.values).max() < 5e-3
    plan = json.loads(ds.attrs["plan"])
    assert len(plan["collision_pairs"]) == 9


def test_recipe_trends_opposite():
    """T_1/T_2 against m_1/m_2: recipe 1 and recipe 2 have opposite trends, each as the
    closure's (docs/physics.md#closure; the paper's Figs. 1-2)."""
    base = load_scene("paper_fig2")
    slope = {}
    for recipe in ("1", "2"):
        r = []
        for mr in (0.1, 0.5):
            scene = base.with_fields({"bath.recipe": recipe, "mass_ratio": mr})
            ds = solve(scene, preset="draft", points=16, **COARSE)
            check_ok(ds)
            ratio = float(ds.temperature_ratio)
            closure = closure_temperatures(scene).temperature_ratio
            assert abs(ratio / closure - 1) < 0.05
            r.append((ratio, closure))
        slope[recipe] = (r[1][0] - r[0][0], r[1][1] - r[0][1])
        assert np.sign(slope[recipe][0]) == np.sign(slope[recipe][1]) != 0
    assert np.sign(slope["1"][0]) == -np.sign(slope["2"][0])


# ------------------------------------------------------------------ slow: convergence
@pytest.fixture(scope="module")
def ladder(standard):
    scene = load_scene("paper_default")
    out = {"draft": solve(scene, preset="draft"), "standard": standard,
           "fine": solve(scene, preset="fine")}
    for ds in out.values():
        check_ok(ds)
    return out


@pytest.mark.slow
def test_convergence_standard_vs_fine(ladder):
    """T_1/T_2 within 1e-4 (relative) and a2 within 1e-4 (absolute) of the converged
    limit; the fine preset stands in for the limit (its own error is far smaller)."""
    s, f = ladder["standard"], ladder["fine"]
    assert abs(float(s.temperature_ratio) / float(f.temperature_ratio) - 1) < 1e-4
    assert np.abs(s.temperature.values / f.temperature.values - 1).max() < 1e-4
    assert np.abs(s.a2.values - f.a2.values).max() < 1e-4
    assert np.abs(s.a3.values - f.a3.values).max() < 1e-4
    # the reported error estimate of the standard preset covers the difference
    diff = abs(float(s.temperature_ratio) - float(f.temperature_ratio))
    assert diff < 3 * float(s.temperature_ratio_error) + 1e-7


@pytest.mark.slow
def test_identities_decrease_under_refinement(ladder):
    res = {k: max(np.abs(ds.energy_residual.values).max(),
                  np.abs(ds.fourth_moment_residual.values).max()) for k, ds in ladder.items()}
    assert res["standard"] < 1e-3
    assert res["fine"] < res["standard"] < res["draft"], res


@pytest.mark.slow
def test_tail_exponent_converged(ladder):
    k = list(TAIL_C).index(5)
    b_s = ladder["standard"].tail_exponent.values[:, k]
    b_f = ladder["fine"].tail_exponent.values[:, k]
    assert np.all(np.isfinite(b_s)) and np.abs(b_s - b_f).max() < 0.01
    for ds in ladder.values():
        f = ds.f.values
        assert np.all(f[:, -1] / f[:, 0] <= 1e-20)


@pytest.mark.slow
def test_strong_inelasticity_standard():
    """alpha = 0.2, mass ratio 10 (the hard scene): converged, identities small."""
    ds = solve(load_scene("inelastic_alpha02_mass10"), preset="standard")
    check_ok(ds)
    assert np.abs(ds.energy_residual.values).max() < 1e-3
    assert np.abs(ds.fourth_moment_residual.values).max() < 1e-3


@pytest.mark.slow
def test_three_species_standard():
    scene = load_scene("three_species")
    ds = solve(scene, preset="standard")
    check_ok(ds)
    assert np.abs(ds.energy_residual.values).max() < 1e-3
    assert np.abs(ds.fourth_moment_residual.values).max() < 1e-3
    coarse = solve(scene, preset="draft", points=16, **COARSE)
    assert np.abs(coarse.temperature.values / ds.temperature.values - 1).max() < 5e-3


@pytest.mark.slow
def test_identical_species_split_3d_standard():
    one = solve(scene_from([(2.0, 0.4)], alpha=0.7, d=3), preset="standard")
    two = solve(scene_from([(2.0, 0.1), (2.0, 0.3)], alpha=0.7, d=3), preset="standard")
    check_ok(one)
    check_ok(two)
    assert np.abs(two.temperature.values / float(one.temperature[0]) - 1).max() < 1e-7
    assert np.abs(two.a2.values - float(one.a2[0])).max() < 1e-7
