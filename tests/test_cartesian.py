"""Invariants of the Cartesian (anisotropic, d = 2) representation on tiny grids.

Interpolant exactness, the elastic Maxwellian as an exact discrete fixed point, mass and momentum
conservation of the collision operator to round-off, the bath operator's fixed point (drifting
anisotropic Maxwellian), its exact mass and momentum balance, and the scene checks. Physics:
docs/physics.md#collision-rule and docs/physics.md#heat-bath and docs/physics.md#exact-identities and docs/physics.md#anisotropy (docs of kinetic.anisotropic).
"""
import numpy as np
import pytest

from kinetic.anisotropic import Driving, Problem, balance_residuals, build, driving
from kinetic.grid.cartesian import CartesianGrid
from kinetic.operators.cartesian_collision import (CartesianCollisionOperator,
                                                   CartesianResolution, direction_rule)
from kinetic.operators.cartesian_fp import CartesianFokkerPlanck, difference_matrices
from kinetic.scene import SceneError, load_scene

TINY = CartesianResolution(partner=3, panel_width=1.5, partner_range=6.0, angles=8, impact=2)


def mixture(alpha=0.5):
    return load_scene("paper_default").with_fields({"alpha": alpha})


def grids_for(scene, T, N=12, drift=((0.0, 0.0), (0.0, 0.0)), c_max=7.0):
    return [CartesianGrid(N, tuple(drift[i]), (float(np.sqrt(2 * T[i][0] / m)),
                                               float(np.sqrt(2 * T[i][1] / m))), c_max)
            for i, m in enumerate(scene.masses)]


def test_interpolant_exact_for_quadratics_everywhere():
    g = CartesianGrid(12, (0.3, -0.2), (1.0, 1.4), 6.0)
    X, Y = g.mesh
    u = 0.2 - 0.7 * (X - 0.5) ** 2 - 0.3 * (Y + 0.1) ** 2 + 0.05 * X * Y
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-25, 25, 3000), rng.uniform(-25, 25, 3000)
    exact = 0.2 - 0.7 * (x - 0.5) ** 2 - 0.3 * (y + 0.1) ** 2 + 0.05 * x * y
    got = g.log_f(u, x, y)
    assert np.max(np.abs(got - exact) / (1 + np.abs(exact))) < 1e-11
    assert np.allclose(g.log_f(u, X, Y), u, atol=1e-12)


def test_cap_stops_growing_extrapolation():
    g = CartesianGrid(12, (0.0, 0.0), (1.0, 1.0), 6.0)
    X, Y = g.mesh
    u = -np.abs(X) + 0.3 * X ** 2            # convex: the quadratic extrapolation grows
    far = g.log_f(u, np.array([60.0]), np.array([0.0]))[0]
    assert far <= CartesianGrid.cap(u) + 1e-12


def test_direction_rule_integrates_trig_polynomials():
    """The periodised lattice is spectrally accurate for smooth periodic integrands."""
    errs = []
    for M in (16, 32):
        c, s, w = direction_rule(M, shift=0.37)
        assert abs(w.sum() - 2 * np.pi) < 1e-12
        th = np.arctan2(s, c)
        errs.append(max(abs(w @ np.cos(k * th)) + abs(w @ np.sin(k * th)) for k in (1, 2, 3)))
    assert errs[0] < 1e-5 and errs[1] < 1e-12


@pytest.mark.parametrize("drift", [(0.0, 0.0), (0.4, -0.3)])
def test_elastic_maxwellian_is_exact_fixed_point(drift):
    """alpha = 1, any masses: a common Maxwellian (drifting, or not) makes every sample of gain
    and loss cancel; the per-pair correction keeps it exact."""
    sc = mixture(1.0)
    T = [[1.0, 1.0]] * 2
    grids = grids_for(sc, T, drift=(drift, drift))
    u = [g.maxwellian_log(n, m, 1.0, drift) for g, n, m in zip(grids, sc.densities, sc.masses)]
    op = CartesianCollisionOperator(sc, grids, TINY, shift=0.31)
    Q, nu, _ = op.evaluate(u)
    for i in range(2):
        assert np.max(np.abs(Q[i] / (nu[i] * np.exp(u[i])))) < 1e-12
    for c in op.corrections.values():
        assert np.allclose(c, [1, 0, 0], atol=1e-13)


def test_elastic_maxwellian_with_bath_whatever_the_grid():
    """Collisions + isotropic bath, alpha = 1: the bath Maxwellian is a discrete steady state to
    round-off on grids of any size and per-axis scale centred at its drift (the discrete mean
    velocity is then zero by symmetry); off-centre grids have the spectrally small error of
    the discrete mean (round-off once h is below about half a thermal speed)."""
    sc = mixture(1.0)
    drv = driving(sc)
    for N, th, c in ((12, [[0.7, 1.3], [1.0, 0.8]], ((0.0, 0.0), (0.0, 0.0))),
                     (13, [[1.0, 1.0], [1.0, 1.0]], ((0.0, 0.0), (0.0, 0.0))),
                     (24, [[0.7, 1.3], [1.0, 0.8]], ((0.1, 0.0), (0.0, -0.2)))):
        grids, op, fps = build(sc, drv, th, np.array(c), N, 6.0, TINY)
        pb = Problem(sc, grids, op, fps)
        u = [g.maxwellian_log(n, m, 1.0) for g, n, m in zip(grids, sc.densities, sc.masses)]
        # density as the grid sees it
        u = [ui + np.log(n / (g.weight * np.exp(ui).sum()))
             for ui, g, n in zip(u, grids, sc.densities)]
        R, _ = pb.residual(np.concatenate([x.ravel() for x in u]))
        assert np.max(np.abs(R)) < 1e-11


def test_collisions_conserve_mass_and_momentum_to_round_off():
    sc = mixture(0.5)
    T = [[0.14, 0.1], [0.3, 0.25]]
    grids = grids_for(sc, T, drift=((0.2, 0.0), (-0.1, 0.1)))
    rng = np.random.default_rng(3)
    u = [g.maxwellian_log(n, m, T[i], (0.3, -0.1)) + 0.2 * rng.normal(size=(12, 12))
         for i, (g, n, m) in enumerate(zip(grids, sc.densities, sc.masses))]
    Q, _, _ = CartesianCollisionOperator(sc, grids, TINY).evaluate(u)
    scale = [g.weight * np.abs(q).sum() for g, q in zip(grids, Q)]
    P = np.zeros(2)
    Pscale = 0.0
    for i, g in enumerate(grids):
        X, Y = g.mesh
        assert abs(g.weight * Q[i].sum()) < 1e-13 * scale[i]
        P += sc.masses[i] * g.weight * np.array([(Q[i] * X).sum(), (Q[i] * Y).sum()])
        Pscale += sc.masses[i] * g.weight * (np.abs(Q[i]) * (np.abs(X) + np.abs(Y))).sum()
    assert np.max(np.abs(P)) < 1e-13 * Pscale


def test_pair_momentum_transfer_agrees_with_weak_form():
    """The corrected transfer (from the strong form) and the analytic weak-form transfer
    -(1+alpha) m_red sigma B_3 <|g| g> agree to the quadrature error."""
    sc = mixture(0.5)
    T = [[0.14, 0.14], [0.3, 0.3]]
    grids = grids_for(sc, T, N=16, drift=((0.3, 0.0), (-0.2, 0.0)))
    u = [g.maxwellian_log(n, m, T[i], ((0.3, 0.0), (-0.2, 0.0))[i])
         for i, (g, n, m) in enumerate(zip(grids, sc.densities, sc.masses))]
    op = CartesianCollisionOperator(sc, grids, CartesianResolution(4, 1.0, 6.0, 16, 3))
    Q, _, _ = op.evaluate(u)
    X, Y = grids[0].mesh
    got = sc.masses[0] * grids[0].weight * np.array([(Q[0] * X).sum(), (Q[0] * Y).sum()])
    weak = op.weak_transfer[(0, 1)]
    assert abs(weak[0]) > 1e-3
    assert abs(got[0] - weak[0]) < 1e-2 * abs(weak[0])   # 3e-3 measured at N = 16


# ------------------------------------------------------------------ bath operator
def test_difference_matrices_exact_for_quadratics():
    D1, D2 = difference_matrices(10, 0.3)
    x = 0.3 * np.arange(10)
    u = 1.0 - 2.0 * x + 0.7 * x ** 2
    assert np.allclose(D1 @ u, -2.0 + 1.4 * x, atol=1e-10)
    assert np.allclose(D2 @ u, 1.4, atol=1e-10)


def test_bath_fixed_point_is_drifting_anisotropic_maxwellian():
    """FP with T_k per axis and an acceleration a: the Maxwellian at T_k drifting with
    a / beta is a fixed point to round-off on a grid centred at the drift (any size), and to
    the spectrally small error of the discrete mean velocity off centre."""
    m, beta, Tk, a = 2.0, 0.3, np.array([1.5, 0.6]), np.array([0.45, -0.15])
    drift = a / beta
    for N, centre, tol in ((11, tuple(drift), 1e-11), (14, tuple(drift), 1e-11),
                           (32, (1.2, -0.3), 1e-9)):
        g = CartesianGrid(N, centre, tuple(np.sqrt(2 * Tk / m)), 6.5)
        fp = CartesianFokkerPlanck(g, beta, beta * Tk / m, a)
        u = g.maxwellian_log(1.0, m, Tk, drift)
        out = fp.evaluate(u)
        assert np.max(np.abs(out / (beta * np.exp(u)))) < tol


def test_bath_mass_and_momentum_balance_exact():
    m, beta, a = 1.0, 0.2, np.array([0.1, 0.0])
    g = CartesianGrid(12, (0.2, 0.0), (1.4, 1.4), 7.0)
    fp = CartesianFokkerPlanck(g, beta, [0.2, 0.3], a)
    X, Y = g.mesh
    u = g.maxwellian_log(1.0, m, 1.0) + 0.3 * np.sin(X) * np.cos(0.5 * Y)
    f = np.exp(u)
    out = fp.evaluate(u)
    W = g.weight
    assert abs(W * out.sum()) < 1e-15 * W * np.abs(out).sum() + 1e-16
    dP = W * np.array([(out * X).sum(), (out * Y).sum()])
    want = W * np.array([(f * (a[0] - beta * X)).sum(), (f * (a[1] - beta * Y)).sum()])
    assert np.allclose(dP, want, rtol=1e-12, atol=1e-15)


def test_bath_acts_as_friction_on_momentum_and_heats_each_axis():
    """Exact moments of FP: d<v_k>/dt = a_k - beta <v_k>; d<v_k^2>/dt = 2 D_k - 2 beta <v_k^2>
    + 2 a_k <v_k> (the latter to the difference error on a smooth f)."""
    m, beta, D, a = 1.0, 0.2, np.array([0.2, 0.35]), np.array([0.1, -0.05])
    g = CartesianGrid(32, (0.0, 0.0), (1.4, 1.4), 7.0)
    fp = CartesianFokkerPlanck(g, beta, D, a)
    X, Y = g.mesh
    u = g.maxwellian_log(1.0, m, [0.8, 1.2], (0.1, 0.2))
    f = np.exp(u)
    out = fp.evaluate(u)
    W = g.weight
    n = W * f.sum()
    v1 = W * np.array([(f * X).sum(), (f * Y).sum()]) / n
    v2 = W * np.array([(f * X * X).sum(), (f * Y * Y).sum()]) / n
    got = W * np.array([(out * X * X).sum(), (out * Y * Y).sum()]) / n
    assert np.allclose(got, 2 * D - 2 * beta * v2 + 2 * a * v1, rtol=1e-9)


# ------------------------------------------------------------------ scene checks
def test_driving_from_arguments_and_errors():
    sc = mixture()
    drv = driving(sc, axis_temperatures=(1.5, 0.5), forces=[[0.1, 0.0], [0.0, 0.0]])
    assert isinstance(drv, Driving)
    assert np.allclose(drv.diffusion[:, 0] / drv.diffusion[:, 1], 3.0)
    assert np.allclose(drv.accel[0], [0.1 / sc.masses[0], 0.0])
    with pytest.raises(SceneError, match="bath.temperature"):
        driving(sc, axis_temperatures=(1.0, -1.0))
    with pytest.raises(SceneError, match="bath.temperature"):
        driving(sc, axis_temperatures=(1.0, 1.0, 1.0))
    wn = load_scene("one_species_white_noise")
    with pytest.raises(SceneError, match="white_noise"):
        driving(wn, forces=[[0.1, 0.0]])
    with pytest.raises(SceneError, match="dimension"):
        driving(load_scene("spheres_3d"))


def test_balance_identities_of_the_bath_maxwellian_vanish():
    """Elastic collisions + bath: at the bath Maxwellian both sides of the exact momentum and
    per-axis energy identities vanish: momentum to round-off (by symmetry), energy to the
    discretisation error of the weak-form double sum (it has the |g|^3 kink at g = 0; 1.9e-3,
    8.3e-5, 3.7e-6 measured at N = 16, 24, 32 with c_max = 6)."""
    sc = mixture(1.0)
    drv = driving(sc)
    grids = grids_for(sc, [[1.0, 1.0]] * 2, N=32, c_max=6.0)
    u = [g.maxwellian_log(n, m, 1.0) for g, n, m in zip(grids, sc.densities, sc.masses)]
    mres, eres = balance_residuals(sc, drv, grids, u)
    assert np.max(np.abs(mres)) < 1e-10
    assert np.max(np.abs(eres)) < 1e-5


def test_marginal_pdfs_of_a_maxwellian_are_unit_gaussians():
    """Exact bin averages (from the error function) of the unit Gaussian and of 2 c exp(-c^2):
    the interpolant of a Maxwellian is exact, so only the quadratures' errors remain (the
    earlier sub-sampled histograms aliased by 1-2 %)."""
    from scipy.special import erf

    from kinetic.dataset import COMPONENT_EDGES, SPEED_EDGES

    E, S = COMPONENT_EDGES, SPEED_EDGES
    g = CartesianGrid(24, (0.3, 0.0), (1.3, 0.8), 6.5)
    u = g.maxwellian_log(1.0, 1.0, [0.845, 0.32], (0.3, 0.0))
    mom = g.moments(u, 1.0)
    px, py = g.component_pdfs(u, 1.0, mom, E)
    gauss = 0.5 * np.diff(erf(E / np.sqrt(2))) / np.diff(E)
    assert np.max(np.abs(px - gauss)) < 1e-6 and np.max(np.abs(py - gauss)) < 1e-6
    g = CartesianGrid(24, (0.3, 0.0), (1.3, 1.3), 6.5)      # isotropic: pdf 2 c exp(-c^2)
    u = g.maxwellian_log(1.0, 1.0, 0.845, (0.3, 0.0))
    ps = g.speed_pdf(u, 1.0, g.moments(u, 1.0), S)
    exact = -np.diff(np.exp(-S ** 2)) / np.diff(S)
    assert np.max(np.abs(ps - exact)[S[1:] < 4.0]) < 1e-6


def test_nonlocal_jacobian_matches_finite_differences():
    """The analytic Jacobian (local sparse part + nonlocal dense part, corrections to first
    order) of the steady residual against central differences at a perturbed state: the
    two-level preconditioner's coarse operator. Without the corrections' terms the error
    was 0.24, without the momentum-target term 0.09 (measured at 12 x 12)."""
    import scipy.sparse as sp
    from kinetic.operators.cartesian_collision import CartesianResolution
    from kinetic.operators.cartesian_jacobian import nonlocal_jacobian
    from kinetic.solvers.cartesian_two_level import TwoLevelProblem

    sc = load_scene("paper_default")
    drv = driving(sc)
    theta = np.array([[0.15, 0.13], [0.3, 0.28]])
    grids, op, fps = build(sc, drv, theta, np.zeros((2, 2)), 10, 6.0,
                           CartesianResolution(2, 1.5, 5.0, 6, 2))
    pb = TwoLevelProblem(sc, grids, op, fps)
    rng = np.random.default_rng(1)
    u = [g.maxwellian_log(sc.densities[i], sc.masses[i], 1.1 * theta[i])
         + 0.05 * rng.standard_normal((10, 10)) for i, g in enumerate(grids)]
    x = np.concatenate([a.ravel() for a in u])
    R, (nu, gain) = pb.residual(x)
    A = nonlocal_jacobian(pb, u, gain, nu) + sp.block_diag(pb._local(u, (nu, gain), 0.0)).toarray()
    J = np.zeros_like(A)
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = 1e-6
        J[:, k] = (pb.residual(x + e)[0] - pb.residual(x - e)[0]) / 2e-6
    assert np.linalg.norm(A - J) < 0.02 * np.linalg.norm(J)


def test_quadrature_defect_turns_the_cheap_residual_into_the_accurate_one():
    """The defect source (``operators.cartesian_defect``): at the state where it was measured
    the cheap residual plus the defect is the accurate residual (to round-off), and carried to
    a finer grid of the same extent it reproduces a quadratic function of velocity exactly
    (the interpolant's property; a transposed axis or a shifted node would break it)."""
    from kinetic.operators.cartesian_defect import carry_defect, quadrature_defect

    sc = load_scene("paper_default")
    drv = driving(sc)
    theta = np.array([[0.15, 0.13], [0.3, 0.28]])
    cheap = build(sc, drv, theta, np.zeros((2, 2)), 10, 6.0, TINY)
    accurate = build(sc, drv, theta, np.zeros((2, 2)), 10, 6.0,
                     CartesianResolution(3, 1.0, 5.0, 10, 3))
    pa, pc = Problem(sc, *accurate), Problem(sc, *cheap)
    u = [g.maxwellian_log(sc.densities[i], sc.masses[i], 1.1 * theta[i])
         for i, g in enumerate(cheap[0])]
    d = quadrature_defect(pa, pc, u)
    assert max(np.abs(x).max() for x in d) > 1e-4        # the two quadratures differ
    x = np.concatenate([a.ravel() for a in u])
    corrected = Problem(sc, *cheap, source=d)
    assert np.allclose(corrected.residual(x)[0], pa.residual(x)[0], rtol=0, atol=1e-12)
    fine = build(sc, drv, theta, np.zeros((2, 2)), 16, 6.0, TINY)[0]
    quad = [lambda X, Y: 0.3 + X - 2 * Y + X * Y - 0.5 * Y * Y] * 2
    out = carry_defect(cheap[0], [q(*g.mesh) for q, g in zip(quad, cheap[0])], fine)
    for q, g, o in zip(quad, fine, out):
        assert np.allclose(o, q(*g.mesh), atol=1e-10)


def test_preconditioned_richardson_reaches_the_newton_solution():
    """x <- x - M^-1 R(x) with the dense two-level preconditioner (M = L + K, the Jacobian
    but for the corrections' second-order terms) from a perturbed steady state converges to
    the Newton-Krylov solution; the residual falls at every iteration."""
    from kinetic.anisotropic import maxwellian_start
    from kinetic.solvers.cartesian_two_level import TwoLevelProblem
    from kinetic.solvers.anderson import preconditioned_richardson
    from kinetic.solvers.newton_krylov import newton_krylov

    sc = load_scene("paper_default")
    drv = driving(sc)
    theta = np.array([[0.14, 0.14], [0.29, 0.29]])
    grids, op, fps = build(sc, drv, theta, np.zeros((2, 2)), 12, 5.0, TINY)
    ref = newton_krylov(Problem(sc, grids, op, fps), maxwellian_start(sc, theta,
                        np.zeros((2, 2)))(grids), tol=1e-9)
    assert ref.converged
    # a smooth perturbation (1 % in temperature, a small skew): tail noise would make the
    # relative residual of the bath term huge
    u0 = [u + 0.01 * ((g.mesh[0] / g.thermal_speed[0]) ** 2
                      + 0.3 * g.mesh[1] / g.thermal_speed[1]) for u, g in zip(ref.u, grids)]
    seen = []
    r = preconditioned_richardson(TwoLevelProblem(sc, grids, op, fps), u0, tol=1e-8,
                                  max_iter=30, progress=lambda k, res: seen.append(res))
    assert r.converged, r.message
    assert np.all(np.diff(seen) < 0)
    for a, b in zip(r.u, ref.u):
        assert np.abs(a - b).max() < 1e-6


def test_defect_pipeline_reduces_to_the_direct_solve_and_covers_its_temperature_error():
    """The defect pipeline (``anisotropic_defect``) with the accurate quadrature equal to the
    cheap one has no defect: its defect part vanishes and it returns the direct
    solution on the finer grid, within its iteration part. With an accurate quadrature its
    T_i land nearer the accurate solution on the finer grid than the cheap one's, within the
    error bar. (At these tiny grids the defect part alone, 2 |effect of d_12 - d_10|, does not
    bound the carried defect's effect, 5.2e-5 against 3.1e-5 in T_1; a2 of the light species
    is not nearer than the cheap one's, and a2 of the heavy one misses the accurate 16 x 16
    value by 9.79e-4 against its bar 9.76e-4.)"""
    from dataclasses import replace

    from kinetic import anisotropic as an
    from kinetic.anisotropic_defect import defect_pipeline

    sc = load_scene("paper_default")
    drv = driving(sc)
    theta = np.array([[0.14, 0.14], [0.29, 0.29]])
    drift = np.zeros((2, 2))
    p = replace(an.PRESETS["draft"], points=(12, 16), defect_points=0, defect_check=10,
                coarse_points=8,
                resolution=TINY, defect=TINY, tol=1e-5, defect_tol=1e-7, c_max=5.0,
                quadrature_points=8)
    # the start of the pipeline's first grid as in ``solve``: a sizing solve
    start = an.transfer_start(an.solve_on(sc, drv, theta, drift, 10, 5.0, TINY,
                                          an.maxwellian_start(sc, theta, drift), 1e-3))
    sols, best, err, parts, calls, stages = defect_pipeline(sc, drv, p, theta, drift, start,
                                                            lambda s: None)
    assert all(s.result.converged for s in sols)
    direct = an.solve_on(sc, drv, theta, drift, 16, 5.0, TINY, start, 1e-9)
    for k, v in an._scalars(sc, direct).items():
        assert np.all(np.abs(best[k] - v) <= parts["iteration"][k] + 1e-9)
    assert np.all(parts["defect"]["temperature"] < 1e-12)
    # the quadrature part: the effect of the refined quadrature's defect on the 8 x 8 grid
    assert np.all((parts["quadrature"]["temperature"] > 0)
                  & (parts["quadrature"]["temperature"] < 1e-2))
    accurate = CartesianResolution(3, 1.0, 5.0, 10, 3)
    q = replace(p, defect=accurate)
    sols, best, err, parts, calls, stages = defect_pipeline(sc, drv, q, theta, drift, start,
                                                            lambda s: None)
    A = an._scalars(sc, an.solve_on(sc, drv, theta, drift, 16, 5.0, accurate, start, 1e-9))
    miss = np.abs(best["temperature"] - A["temperature"])
    assert np.all(miss < np.abs(an._scalars(sc, direct)["temperature"] - A["temperature"]))
    assert np.all(miss <= err["temperature"])
    assert [s[0] for s in stages][-1] == "16^2 cheap + defect"
