"""Invariants of the axisymmetric (d = 3, one distinguished axis) representation on tiny grids,
and (slow) its steady states against the radial solver and the DSMC.

Interpolant exactness across the axis, the radial weights, the elastic Maxwellian as an exact
discrete fixed point (with and without the bath), mass per species and total parallel momentum
conserved by collisions to round-off, the elastic energy balance (strong form against the
independent weak-form quadrature), the bath operator's fixed point and its exact balances.
Physics: docs/physics.md#collision-rule, #heat-bath, #exact-identities, #anisotropy.
"""
import numpy as np
import pytest

from kinetic import axisymmetric as ax
from kinetic.grid.axisymmetric import AxisymmetricGrid, radial_weights
from kinetic.operators.axisymmetric_collision import (AxisymmetricCollisionOperator,
                                                      AxisymmetricResolution, weak_moments)
from kinetic.operators.axisymmetric_fp import AxisymmetricFokkerPlanck
from kinetic.scene import SceneError, load_scene
from kinetic.solvers.newton_krylov import Problem

TINY = AxisymmetricResolution(partner=2, panel_width=2.0, partner_range=6.0, polar=4,
                              azimuth=2, impact=2, impact_azimuths=3)


def spheres(alpha=0.5):
    return load_scene("spheres_3d").with_fields({"alpha": alpha})


def grids_for(scene, T, N=10, drift=(0.0, 0.0), c_max=6.5):
    return [AxisymmetricGrid(N, float(drift[i]), (float(np.sqrt(2 * T[i][0] / m)),
                                                  float(np.sqrt(2 * T[i][1] / m))), c_max)
            for i, m in enumerate(scene.masses)]


def test_interpolant_exact_for_axisymmetric_quadratics():
    g = AxisymmetricGrid(10, 0.3, (1.0, 1.4), 6.0, 8)
    Z, R = g.mesh
    u = 0.2 - 0.7 * (Z - 0.5) ** 2 - 0.3 * R ** 2 + 0.1 * Z
    rng = np.random.default_rng(0)
    z, r = rng.uniform(-25, 25, 3000), rng.uniform(0, 25, 3000)
    r[:200] = rng.uniform(0, g.h[1], 200)           # between the axis and the first node
    exact = 0.2 - 0.7 * (z - 0.5) ** 2 - 0.3 * r ** 2 + 0.1 * z
    assert np.max(np.abs(g.log_f(u, z, r) - exact) / (1 + np.abs(exact))) < 1e-11
    assert np.allclose(g.log_f(u, Z, R), u, atol=1e-12)


def test_interpolant_is_even_across_the_axis():
    """A non-quadratic even u: the interpolant at r -> 0 is smooth (no kink), i.e. its
    derivative in r vanishes at the axis."""
    g = AxisymmetricGrid(10, 0.0, (1.0, 1.0), 6.0)
    Z, R = g.mesh
    u = -np.sqrt(1.0 + R ** 2 + Z ** 2)
    z = np.full(3, 0.1)
    d = g.log_f(u, z, np.array([0.0, 1e-4, 2e-4]))
    assert abs(d[1] - d[0]) < 1e-7 and abs(d[2] - d[0]) < 1e-7


def test_radial_weights_high_order():
    """int_0^inf 2 pi r F dr of an even F, error of the corrected rule against the midpoint."""
    for M, tol in ((16, 1e-4), (24, 1e-5)):
        h = 9.0 / M
        w = radial_weights(M, h)
        r = (np.arange(M) + 0.5) * h
        F = np.exp(-r ** 2 / 2) * (1 + 0.3 * r ** 2)
        exact = 2 * np.pi * (1 + 0.6)
        err = abs(w @ F - exact) / exact
        assert err < tol
        assert abs(2 * np.pi * h * (r @ F) - exact) / exact > 50 * err     # plain midpoint


@pytest.mark.parametrize("drift", [0.0, 0.3])
def test_elastic_maxwellian_is_exact_fixed_point(drift):
    sc = spheres(1.0)
    grids = grids_for(sc, [[1.0, 1.0]] * 2, drift=(drift, drift))
    u = [g.maxwellian_log(n, m, 1.0, drift) for g, n, m in zip(grids, sc.densities, sc.masses)]
    op = AxisymmetricCollisionOperator(sc, grids, TINY, shift=0.31)
    Q, nu, _ = op.evaluate(u)
    for i in range(2):
        assert np.max(np.abs(Q[i] / (nu[i] * np.exp(u[i])))) < 1e-12
    for c in op.corrections.values():
        assert np.allclose(c, [1, 0], atol=1e-13)


@pytest.mark.parametrize("N,ratio", [(8, 1.0), (10, 1.2), (12, 0.75)])
def test_elastic_maxwellian_with_bath_whatever_the_grid(N, ratio):
    """Collisions + isotropic bath, alpha = 1: the bath Maxwellian is a discrete steady state to
    round-off on grids of any size and per-direction scale."""
    sc = spheres(1.0)
    drv = ax.driving(sc)
    grids, op, fps = ax.build(sc, drv, [[0.7, 1.3], [1.1, 0.9]], [0.0, 0.0], N, 6.0, TINY,
                              perp_ratio=ratio)
    prob = Problem(sc, grids, op, fps)
    u = [g.maxwellian_log(n, m, 1.0) for g, n, m in zip(grids, sc.densities, sc.masses)]
    x = np.concatenate([a.ravel() for a in u])
    R, _ = prob.residual(x)
    # the mass term: the discrete density of the exact Maxwellian differs from n by the
    # weights' error, a constant over the nodes; everything else cancels to round-off
    for Ri, g, ui, n in zip(prob.split(R), grids, u, sc.densities):
        mass = ((g.weight * np.exp(ui)).sum() - n) / n
        assert np.max(np.abs(Ri - mass)) < 1e-12


def test_mass_and_momentum_conserved_to_round_off():
    """Inelastic mixture, anisotropic drifting non-Maxwellian states: every pair conserves the
    mass of its species, the pairs together the parallel momentum (round-off)."""
    sc = spheres(0.6)
    T = [[0.8, 1.2], [1.5, 0.7]]
    grids = grids_for(sc, T, drift=(0.2, -0.1))
    rng = np.random.default_rng(3)
    u = []
    for g, n, m, th, d in zip(grids, sc.densities, sc.masses, T, (0.2, -0.1)):
        Z, R = g.mesh
        u.append(g.maxwellian_log(n, m, th, d) + 0.05 * rng.standard_normal(Z.shape)
                 - 0.02 * ((Z - d) ** 2 * m / th[0]) ** 1.5)
    op = AxisymmetricCollisionOperator(sc, grids, TINY, shift=0.17)
    Q, nu, _ = op.evaluate(u)
    P = 0.0
    scale = 0.0
    for i, g in enumerate(grids):
        f = np.exp(u[i])
        W, Z = g.weight, g.mesh[0]
        loss = (W * nu[i] * f).sum()
        assert abs((W * Q[i]).sum()) < 1e-13 * loss
        P += sc.masses[i] * (W * Q[i] * Z).sum()
        scale += sc.masses[i] * (W * nu[i] * f * np.abs(Z)).sum()
    assert abs(P) < 1e-13 * scale
    # the correction is a quadrature error: small, not zero
    c = np.array(list(op.corrections.values()))
    assert np.all(np.abs(c[:, 0] - 1) < 0.15) and np.any(np.abs(c[:, 0] - 1) > 1e-8)


def test_elastic_energy_balance_identity():
    """alpha = 1, two species at different anisotropic temperatures: the strong-form energy
    exchange of each species and direction agrees with the independent weak-form quadrature,
    and the total energy change is small against the turnover (exact for the weak form)."""
    sc = spheres(1.0)
    T = [[0.8, 1.3], [1.6, 0.9]]
    grids = grids_for(sc, T, N=12)
    u = [g.maxwellian_log(n, m, th) for g, n, m, th in zip(grids, sc.densities, sc.masses, T)]
    # the default quadrature: within 3 % of the weak form (0.2 % with 96768 samples per node)
    op = AxisymmetricCollisionOperator(sc, grids, AxisymmetricResolution(), shift=0.4)
    Q, _, _ = op.evaluate(u)
    weak, gross = weak_moments(sc, grids, u)
    total, exch = 0.0, 0.0
    ref = np.abs(weak[:, 1:]).max()
    for i, g in enumerate(grids):
        Z, R = g.mesh
        strong = np.array([(g.weight * Q[i] * Z * Z).sum(), (g.weight * Q[i] * R * R).sum()])
        assert np.all(np.abs(strong - weak[i, 1:]) < 0.04 * ref)
        total += 0.5 * sc.masses[i] * strong.sum()
        exch += 0.5 * sc.masses[i] * np.abs(strong).sum()     # turnover between directions
    assert abs(weak[:, 1:].sum(1) @ (0.5 * sc.masses)) < 1e-12 * exch   # weak form: exact
    assert abs(total) < 0.02 * exch


def test_bath_fixed_point_and_balances():
    """The bath operator alone: the drifting anisotropic Maxwellian with T_k = m D_k / beta and
    drift a / beta is reproduced exactly; mass and parallel momentum balances are exact for any
    f."""
    g = AxisymmetricGrid(12, 0.5, (1.1, 0.8), 6.5, 10)
    m, beta, D, a = 0.5, 0.3, (0.3 * 1.5 / 0.5, 0.3 * 0.7 / 0.5), 0.15
    fp = AxisymmetricFokkerPlanck(g, beta, D, a)
    u = g.maxwellian_log(0.4, m, (1.5, 0.7), a / beta)
    assert np.max(np.abs(fp.evaluate(u)) / np.exp(u).max()) < 1e-12
    rng = np.random.default_rng(1)
    u2 = u + 0.1 * rng.standard_normal(u.shape)
    F, f, W, Z = fp.evaluate(u2), np.exp(u2), g.weight, g.mesh[0]
    assert abs((W * F).sum()) < 1e-13 * (W * np.abs(F)).sum()
    assert abs((W * F * Z).sum() - (W * f * (a - beta * Z)).sum()) < 1e-12 * (W * f).sum()


def test_scene_checks():
    sc = load_scene("spheres_3d")
    with pytest.raises(SceneError, match="T_x = T_y"):
        ax.driving(sc, axis_temperatures=(1.0, 2.0, 1.0))
    with pytest.raises(SceneError, match="along z"):
        ax.driving(sc, forces=[[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])
    with pytest.raises(SceneError, match="d = 3"):
        ax.driving(load_scene("paper_default"))
    drv = ax.driving(sc, axis_temperatures=(0.8, 0.8, 1.4), forces=[[0, 0, 0.1], [0, 0, 0]])
    assert np.allclose(drv.axis_temperatures, [1.4, 0.8])
    assert np.allclose(drv.accel[:, 0], [0.1 / 0.5, 0.0])


def test_plan_and_run_choose_the_axisymmetric_grid_in_3d(monkeypatch):
    """A d = 3 anisotropic scene plans and runs on the axisymmetric grids (kinetic plan, the
    grid method's dispatch, its default preset), isotropic d = 3 scenes stay radial, and a
    representation of the other dimension is refused by name."""
    from kinetic.errors import SolverError
    from kinetic.methods import grid_run
    from kinetic.plan import make_plan, representation

    iso = load_scene("spheres_3d")
    aniso = iso.with_field("bath.temperature", [0.7, 0.7, 1.6])
    assert representation(iso) == "radial"
    assert representation(aniso) == "axisymmetric"
    assert make_plan(aniso)["representation"].startswith("axisymmetric grid per species")
    for scene, wrong in ((aniso, "cartesian"), (load_scene("paper_default").with_field(
            "bath.temperature", [1.5, 0.5]), "axisymmetric")):
        with pytest.raises(SolverError, match=f"grid.representation = '{wrong}'"):
            representation(scene.with_field("grid.representation", wrong))
    seen = {}

    def fake_solve(scene, preset, progress=None):
        seen.update(preset=preset, dimension=scene.dimension)
        return "dataset"
    monkeypatch.setattr(ax, "solve", fake_solve)
    assert grid_run.run(aniso) == "dataset"
    assert seen == {"preset": "standard", "dimension": 3}


@pytest.mark.slow
def test_isotropic_scene_against_radial_solver():
    """spheres_3d (isotropic bath) on the axisymmetric grids against the radial solver: T_i and
    a2 within the two error estimates; the two directions agree (isotropy)."""
    import kinetic
    sc = load_scene("spheres_3d")
    axi = ax.solve(sc)
    rad = kinetic.solve(sc, preset="fine")
    for k in ("temperature", "a2"):
        diff = np.abs(axi[k].values - rad[k].values)
        assert np.all(diff < axi[k + "_error"].values + rad[k + "_error"].values), k
    Tk = axi["temperature_axis"].values
    assert np.all(np.abs(Tk[:, 0] - Tk[:, 1]) < 2 * axi["temperature_axis_error"].values.max(1))


@pytest.mark.slow
def test_anisotropic_bath_against_dsmc():
    """spheres_3d with bath rate 1 and T_b = (0.7, 0.7, 1.6): T_i per direction and a2 against
    the DSMC (which takes the same per-axis bath) within 3 combined errors."""
    from dsmc_check import homogeneous
    sc = load_scene("spheres_3d").with_fields({"bath.temperature": [0.7, 0.7, 1.6],
                                               "bath.rate": 1.0})
    axi = ax.solve(sc)
    mc = homogeneous.run(sc, particles=20000, time=2000 * sc.mean_free_time(), seed=1,
                         progress=False)
    Tm = mc["temperature_axis"].values          # (S, 3): x, y, z
    Tm_err = mc["temperature_axis_stderr"].values
    pairs = [(axi["temperature_axis"].values[:, 0], axi["temperature_axis_error"].values[:, 0],
              Tm[:, 2], Tm_err[:, 2]),
             (axi["temperature_axis"].values[:, 1], axi["temperature_axis_error"].values[:, 1],
              0.5 * (Tm[:, 0] + Tm[:, 1]), 0.5 * np.hypot(Tm_err[:, 0], Tm_err[:, 1])),
             (axi["a2"].values, axi["a2_error"].values, mc["a2"].values,
              mc["a2_stderr"].values)]
    for a, ea, b, eb in pairs:
        assert np.all(np.abs(a - b) < 3 * np.hypot(ea, eb))


def test_pdfs_of_a_bi_maxwellian_are_exact():
    """Exact bin averages (from the error function) of the unit Gaussian for the parallel and a
    perpendicular component of a drifting bi-Maxwellian, and of the 3-D speed pdf
    4 c^2 exp(-c^2) / sqrt(pi) for an isotropic one: the interpolant is exact for these, so
    only the quadratures' errors remain (the sub-sampled histograms used before aliased)."""
    from scipy.special import erf

    from kinetic.dataset import COMPONENT_EDGES as E
    from kinetic.dataset import SPEED_EDGES as S
    from kinetic.grid.axisymmetric import AxisymmetricGrid

    g = AxisymmetricGrid(24, 0.3, (1.3, 0.9), 6.5, perp_points=20)
    u = g.maxwellian_log(1.0, 1.0, (0.845, 0.405), 0.3)
    pz, px = g.component_pdfs(u, 1.0, g.moments(u, 1.0), E)
    gauss = 0.5 * np.diff(erf(E / np.sqrt(2))) / np.diff(E)
    assert np.max(np.abs(pz - gauss)) < 1e-10
    assert np.max(np.abs(px - gauss)) < 2e-5       # T_perp's radial rule: 5e-6 relative
    g = AxisymmetricGrid(24, 0.3, (1.3, 1.3), 6.5)
    u = g.maxwellian_log(1.0, 1.0, (0.845, 0.845), 0.3)
    ps = g.speed_pdf(u, 1.0, g.moments(u, 1.0), S)
    exact = np.diff(erf(S) - 2 * S * np.exp(-S ** 2) / np.sqrt(np.pi)) / np.diff(S)
    assert np.max(np.abs(ps - exact)[S[1:] < 4.0]) < 1e-5


#: the force test's grids: the standard quadrature (its refined check included) on the grids
#: of the quick preset, no sizing pass (the closure places the grids at small force)
FORCE_TEST_PRESET = ax.AxisymmetricPreset(points=(12, 16), sizing_points=0)


@pytest.mark.slow
def test_force_against_dsmc_and_closure_mobility():
    """spheres_3d with the force (0, 0, 0.1) on the light species (linear response, drift about
    half its thermal speed): T_par, T_perp, the drift along z and a2 of both species against
    the DSMC of the same scene within 3 combined errors (a reversed or doubled force term moves
    the drifts by 100 % against errors below 1 %); the mobility u_i / F against the closure's
    Maxwellian linear response within 3 % (grid -1.0 % and +0.1 % at the standard preset,
    tests/benchmarks/axisymmetric_force.py)."""
    from benchmarks.axisymmetric_force import closure_reference, comparison_rows, forced_scene
    from dsmc_check import homogeneous

    F = 0.1
    sc = forced_scene(F)
    grid = ax.solve(sc, preset=FORCE_TEST_PRESET)
    mc = homogeneous.run(sc, particles=20000, time=800 * sc.mean_free_time(), seed=1,
                         progress=False)
    for name, species, a, ea, b, eb in comparison_rows(sc, grid, mc):
        assert abs(a - b) < 3 * np.hypot(ea, eb), (name, species, a, ea, b, eb)
    mob = grid["mobility"].values[0, 0], grid["drift_velocity"].values[1, 0] / F
    M = closure_reference(sc)[:, 0]
    assert np.all(np.abs(np.array(mob) / M - 1) < 0.03), (mob, M)
    assert np.isnan(grid["mobility"].values[1, 0])      # no force on the heavy species


def test_preset_without_quadrature_check_says_its_bars_are_incomplete():
    """quick has no quadrature check: its bars hold the grid part only (at a force 0.1 they
    missed T_perp by 3.8 errors against the DSMC), so the result says so and is not status 0."""
    sc = load_scene("spheres_3d").with_field("bath.temperature", [0.8, 0.8, 1.4])
    ds = ax.solve(sc, "quick", points=(8, 10))
    assert int(ds["status"]) >= 1
    assert "no quadrature check" in ds.attrs["message"]
    assert "no quadrature check" in ds["temperature_axis_error"].attrs["comment"]
