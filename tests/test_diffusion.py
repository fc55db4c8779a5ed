"""Self-diffusion from the DSMC velocity autocorrelation and the Einstein ratio
(dsmc_check.diffusion; docs/physics.md#anisotropy and docs/physics.md#heat-bath)."""
import math

import numpy as np
import pytest

from dsmc_check import diffusion as df
from dsmc_check.system import build_system
from kinetic.scene import load_scene


def _bath_only(n=400, masses=(1.0, 4.0), beta=(1.0, 0.5), tb=1.0):
    """Two species, no collisions (diameters 1e-9: rate ~1e-9 of a unit-diameter gas), recipe-2
    style friction beta_i and D_i = beta_i T_b / m_i."""
    m, b = np.array(masses), np.array(beta)
    return build_system(2, m, [1e-9, 1e-9], [1.0, 1.0], np.ones((2, 2)), b, b * tb / m, n)


def test_accumulator_equals_the_direct_sums():
    """The streaming window sums against the brute-force Green-Kubo sums on random data."""
    rng = np.random.default_rng(4)
    n, rows, d, L, dt = 60, 7, 2, 5, 0.3
    offsets = np.array([0, 3, 7])
    v = rng.standard_normal((n, rows, d))
    acc = df.VacfAccumulator(offsets, L, dt, d, curve_origins=L + 1)
    for k in range(n):
        acc.add(v[k])
    w = np.ones(L + 1)
    w[[0, -1]] = 0.5
    x = np.array([[np.mean(np.einsum("rd,lrd,l->r", v[k, o0:o1], v[k:k + L + 1, o0:o1], w))
                   * dt / d for o0, o1 in zip(offsets[:-1], offsets[1:])]
                  for k in range(n - L)])
    assert np.allclose(acc.series(), x, rtol=1e-12, atol=1e-12)
    curve = np.array([[np.mean([np.mean(np.sum(v[k, o0:o1] * v[k + lag, o0:o1], axis=1))
                                for k in range(n - lag)])
                       for lag in range(L + 1)] for o0, o1 in zip(offsets[:-1], offsets[1:])])
    assert np.allclose(acc.vacf(), curve, rtol=1e-12)


def test_bath_only_vacf_and_diffusion_are_exact():
    """No collisions: VACF = d (T_b/m) exp(-beta t) and D = T_b/(m beta) (1 - exp(-beta t_L))
    cut at t_L, within 3 standard errors that are themselves below 3 %."""
    s = _bath_only()
    t_lag = 10.0
    raw = df.simulate_vacf(s, 200.0, 0.05, t_lag, seed=1, t_init=np.ones(2), frame="bath")
    r = df.analyse(raw)
    exact = 1.0 / (s.masses * s.beta) * (1.0 - np.exp(-s.beta * t_lag))
    z = (r.self_diffusion - exact) / r.self_diffusion_stderr
    print("D", r.self_diffusion, "+-", r.self_diffusion_stderr, "exact", exact, "z", z)
    assert np.all(np.abs(z) < 3) and np.all(r.self_diffusion_stderr / exact < 0.03)
    lag = r.lag
    for i in range(2):
        ref = 2.0 / s.masses[i] * np.exp(-s.beta[i] * lag)
        assert np.max(np.abs(r.vacf[i] - ref)) < 0.05 * ref[0]
    assert np.all(np.abs(r.temperature - 1.0) < 4 * r.temperature_stderr)


def test_error_bars_match_the_scatter_over_seeds():
    """Batch-means errors (dsmc_check.statistics) against the scatter of 8 independent runs:
    chi^2 per degree of freedom of the 8 estimates about the exact value within [0.25, 2.5]
    (a 2x under- or over-estimate of the error fails)."""
    s = _bath_only(n=100, masses=(1.0, 1.0), beta=(1.0, 1.0))
    exact = 1.0 - math.exp(-8.0)
    chi2 = []
    for seed in range(8):
        r = df.analyse(df.simulate_vacf(s, 160.0, 0.1, 8.0, seed=seed, t_init=np.ones(2),
                                        frame="bath"))
        chi2.extend(((r.self_diffusion - exact) / r.self_diffusion_stderr) ** 2)
    print("chi2/dof", np.mean(chi2))
    assert 0.25 < np.mean(chi2) < 2.5


def test_refused_inputs_name_the_field():
    s = _bath_only()
    with pytest.raises(ValueError, match="max_lag"):
        df.simulate_vacf(s, 100.0, 0.05, 0.05)
    with pytest.raises(ValueError, match="time = 1"):
        df.simulate_vacf(s, 1.0, 0.05, 1.0)
    with pytest.raises(ValueError, match="lag_step"):
        df.simulate_vacf(s, 100.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="frame"):
        df.simulate_vacf(s, 100.0, 0.05, 1.0, frame="lab")
    wn = build_system(2, [1.0], [1.0], [1.0], np.ones((1, 1)), [0.0], [0.5], 20)
    with pytest.raises(ValueError, match="friction"):
        df.simulate_vacf(wn, 100.0, 0.05, 1.0)
    forced = build_system(2, [1.0], [1.0], [1.0], np.ones((1, 1)), [1.0], [1.0], 20,
                          forces=[[0.1, 0.0]])
    with pytest.raises(ValueError, match="force-free"):
        df.simulate_vacf(forced, 100.0, 0.05, 1.0)
    with pytest.raises(ValueError, match="force"):
        df.pulled_halves_scene(load_scene("paper_default"), [0.0, 0.0])


def test_pulled_halves_give_the_tagged_mobility_in_the_closure():
    """Closure (Maxwellian mutual friction, kinetic.anisotropic.closure_mobility) of the halves
    scene: M_ii - M_i,i+S equals the tagged-particle mobility 1 / (m_i beta + sum_j k_ij n_j),
    k_ij = 2 (1 + alpha) m_i m_j/(m_i + m_j) sigma_ij s_ij sqrt(pi/2), friction on a particle
    against every species including its own; and the halves keep the mean free time."""
    from kinetic import anisotropic as an
    sc = load_scene("paper_default")
    h = df.pulled_halves_scene(sc, [0.1, 0.0])
    assert h.n_species == 4 and math.isclose(h.mean_free_time(), sc.mean_free_time())
    T = np.array([0.3, 0.7])
    M = an.closure_mobility(h, temperatures=np.concatenate([T, T]))
    mu = np.diag(M)[:2] - np.diag(M, 2)
    m, n, a = sc.masses, sc.densities, sc.restitution
    ref = []
    for i in range(2):
        k = sum(2 * (1 + a[i, j]) * m[i] * m[j] / (m[i] + m[j]) * sc.sigma[i, j] * n[j]
                * math.sqrt(T[i] / m[i] + T[j] / m[j]) * math.sqrt(math.pi / 2)
                for j in range(2))
        ref.append(1.0 / (m[i] * sc.friction[i] + k))
    assert np.allclose(mu, ref, rtol=1e-10)
    # the species mobility (force on all of species i) is far larger: its own collisions do
    # not resist
    M2 = an.closure_mobility(sc, temperatures=T)
    assert np.all(np.diag(M2) > 3 * mu)


def test_tagged_mobility_reads_both_error_names():
    import xarray as xr
    u = np.array([[0.02, 0.0], [0.01, 0.0], [-0.02, 0.0], [-0.01, 0.0]])
    e = np.full((4, 2), 0.001)
    for key in ("drift_velocity_error", "drift_velocity_stderr"):
        ds = xr.Dataset({"drift_velocity": (("species", "axis"), u),
                         key: (("species", "axis"), e)})
        mu, err = df.tagged_mobility(ds, [0.1, 0.0])
        assert np.allclose(mu, [0.2, 0.1]) and np.allclose(err, math.sqrt(2) * 0.001 / 0.2)


@pytest.mark.slow
def test_elastic_einstein_ratio_is_one():
    """alpha = 1 with the bath of paper_default (m = 0.5, 5): E_i = mu_i T_i / D_i^self = 1
    (fluctuation-dissipation), the grid's tagged mobility against the DSMC's Green-Kubo D,
    within 3 combined errors of at most 3 %; the DSMC mobility agrees with the grid's at the
    same force."""
    sc = load_scene("paper_default").with_fields({"collisions.restitution": 1.0})
    r = df.einstein_row(sc, preset="quick", particles=2000, time=1000.0,
                        mobility_particles=2000, mobility_time=2000.0)
    e, ee = r["E_grid"]
    print("E_grid", e, "+-", ee, "E_dsmc", r["E_dsmc"], "linearity", r["linearity"])
    assert np.all(np.abs(e - 1) < 3 * ee) and np.all(ee < 0.03)
    g, ge = r["grid"][1]
    md, mde = r["dsmc"]
    assert np.all(np.abs(md - g) < 3 * np.hypot(ge, mde))
