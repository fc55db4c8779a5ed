"""Relaxation in time on the Cartesian (anisotropic, d = 2) grids: kinetic.anisotropic_relax.

The gauge (mass per species and total momentum exact to round-off, the momentum law of the
bath friction, docs/physics.md#anisotropy), a start at the steady solution staying there, the
scene checks, the positivity of the rate's states; on tiny grids the mass and momentum of short
runs from anisotropic starts (tests/test_cartesian_relax_short.py); slow: the isotropisation of
an anisotropic start to the steady solution of the same grids.
"""
import json
from dataclasses import replace

import numpy as np
import pytest

from kinetic import anisotropic as an
from kinetic import anisotropic_relax as ar
from kinetic.anisotropic_relax_loop import integrate
from kinetic.anisotropic_relax_rate import CartesianRate, momentum_law
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.scene import load_scene
from kinetic.scene.initial import Initial

TINY = CartesianResolution(partner=3, panel_width=1.5, partner_range=5.0, angles=8, impact=2)


def scene():
    return load_scene("paper_default")


def test_momentum_law_closed_form_only_for_equal_frictions():
    sc = scene()
    drv = an.driving(sc)
    P0 = np.array([0.3, -0.1])
    law = momentum_law(sc, drv, P0)
    b = drv.friction[0]
    assert np.allclose(law(0.0), P0, rtol=0, atol=1e-15)
    assert np.allclose(law(2.0), P0 * np.exp(-2.0 * b), rtol=1e-14)
    forced = replace(drv, force=np.array([[0.05, 0.0], [0.0, 0.0]]))
    P_inf = sc.densities[0] * 0.05 / b
    assert abs(momentum_law(sc, forced, P0)(1e6)[0] - P_inf) < 1e-12
    unequal = replace(drv, friction=np.array([0.1, 0.02]))
    assert momentum_law(sc, unequal, P0) is None


def test_gauge_makes_mass_and_momentum_exact():
    """Any state y maps to f with sum W f_i = n_i and the total momentum on its law."""
    sc = scene()
    drv = an.driving(sc)
    st = ar.start_of(sc, Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)),
                                 drift=((0.1, -0.05), (0.0, 0.02))))
    p = replace(ar.PRESETS["quick"], points=12, resolution=TINY)
    grids = ar.relax_grids(sc, drv, st, p)
    y = ar.initial_y(grids, st)
    rate = CartesianRate(sc, drv, grids, TINY)
    P0 = rate.momentum(rate.physical(y, 0.0))
    assert abs(P0[0] - sc.densities[0] * sc.masses[0] * 0.1) < 1e-3   # the start's drift
    rate.law = momentum_law(sc, drv, P0)
    rng = np.random.default_rng(1)
    y2 = y + 0.3 * rng.standard_normal(y.size)
    u = rate.physical(y2, 3.0)
    for g, ui, n in zip(grids, u, sc.densities):
        assert abs(g.weight * np.exp(ui).sum() - n) / n < 1e-14
    P = rate.momentum(u)
    assert np.max(np.abs(P - rate.law(3.0))) < 1e-14 * np.abs(P0).max() + 1e-16
    assert np.max(np.abs(rate.law(3.0) - P0 * np.exp(-3.0 * drv.friction[0]))) < 1e-15


def test_steady_start_stays_there():
    """Start at the Newton-Krylov steady state on the same grids: nothing moves (over 30
    collision times; the explicit steps are stability-limited there, h ~ 0.3)."""
    sc = scene()
    drv = an.driving(sc)
    th, dr = an.start_state(sc, drv)
    sol = an.solve_on(sc, drv, th, dr, 12, 6.5, TINY, an.maxwellian_start(sc, th, dr), 1e-10)
    assert sol.result.converged
    y0 = np.concatenate([u.ravel() for u in sol.u])
    # the integrator's own steps (dense=False): the dense output interpolates between steps of
    # up to ~1 collision time at the tolerance rtol = 1e-5 (2.6e-7 off here)
    p = replace(ar.PRESETS["quick"], points=12, resolution=TINY, dense=False)
    ds = integrate(sc, drv, sol.grids, y0, 5.0, np.linspace(0.0, 5.0, 5), p, "quick", None,
                   None, 0.0)
    assert int(ds["status"]) == 0, ds.attrs["message"]
    Tk = ds["temperature_axis_t"].values
    want = np.array([m["temperature_axis"] for m in sol.moments])
    assert np.max(np.abs(Tk - want[None])) < 1e-7
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    P, law = ds["momentum_t"].values, ds["momentum_law_t"].values
    assert np.max(np.abs(P)) < 1e-10                  # the steady solve's own momentum
    # decays exactly as P(0) exp(-beta t): to round-off of the momentum scale sum_i n_i sqrt(m_i T_i)
    # (an absolute 1e-16 on this 1e-11 momentum failed by one ulp in a fresh environment)
    scale = float(np.sum(sc.densities * np.sqrt(sc.masses * want.mean(axis=1))))
    assert np.max(np.abs(P - law)) < 1e-14 * scale
    assert ds["f2d_t"].shape == (5, 2, 12, 12)


def test_bad_input_is_refused():
    sc = scene()
    with pytest.raises(ValueError, match="t_end"):
        ar.relax(sc, -1.0)
    with pytest.raises(ValueError, match="preset"):
        ar.relax(sc, 1.0, preset="nonsense")
    with pytest.raises(ValueError, match="recipe = 'none'"):
        ar.relax(sc.with_field("bath.recipe", "none"), 1.0)
    with pytest.raises(ValueError, match="output_times"):
        ar.relax(sc, 1.0, output_times=[0.5, 2.0])


def _steady_on(sc, drv, grids, u, res):
    """anisotropic.solve_on on exactly ``grids`` (theta = m s^2 / 2, drift = the centre),
    from the state ``u``."""
    th = np.array([[m * s * s / 2 for s in g.thermal_speed] for g, m in zip(grids, sc.masses)])
    dr = np.array([g.centre for g in grids])
    sol = an.solve_on(sc, drv, th, dr, grids[0].points, grids[0].c_max, res, lambda gs: u,
                      1e-10)
    for g, h in zip(grids, sol.grids):
        assert all(np.allclose(a, b, rtol=0, atol=1e-13) for a, b in zip(g.axes, h.axes))
    return sol


@pytest.mark.slow
def test_anisotropic_start_isotropises():
    """paper_default from T_k = (0.2, 0.1), (0.4, 0.2) at N = 16 to t = 30 (DOP853: 63 steps,
    1015 operator calls, 28 s CPU): T_x = T_y per species to the grid's own anisotropy (the
    grids are scaled to the start's wider axis) and the final state the steady solution of
    the same grids and quadrature (T_i,k within 2e-9). With the grids' own extrapolation cap
    (low_cap = 0), the steady solver's discrete equation."""
    sc = scene()
    p = replace(ar.PRESETS["quick"], points=16, resolution=TINY, low_cap=0.0)
    ds = ar.relax(sc, 30.0, output_times=[0.0, 10.0, 30.0], preset=p,
                  initial=Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2))))
    assert int(ds["status"]) == 0, ds.attrs["message"]
    Tk = ds["temperature_axis_t"].values
    assert np.all(np.abs(Tk[0] - [[0.2, 0.1], [0.4, 0.2]]) < 1e-3)
    assert np.all(np.abs(Tk[-1, :, 0] - Tk[-1, :, 1]) < 1e-3)
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    assert np.max(np.abs(ds["momentum_t"].values)) < 1e-13
    st = ar.start_of(sc, Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2))))
    grids = ar.relax_grids(sc, an.driving(sc), st, p)
    u = [np.log(ds["f2d"].values[i]) + np.log(sc.densities[i]) for i in range(2)]
    sol = _steady_on(sc, an.driving(sc), grids, u, TINY)
    assert sol.result.converged
    want = np.array([m["temperature_axis"] for m in sol.moments])
    assert np.max(np.abs(Tk[-1] - want)) < 1e-7        # the quick preset's steady tolerance


@pytest.mark.slow
def test_low_cap_integrates_the_start_that_collapses_without_it():
    """T_x = 1.6 T_i, T_y = 0.6 T_i (the notebook's start) at N = 16: with the grids' own
    extrapolation cap the steps collapse at t = 0 (fail fast, status 2); with the low cap of
    anisotropic_relax.RelaxGrid it reaches t = 1 (measured 36 steps, 15 s CPU) with the
    anisotropy decaying, mass exact and the momentum zero."""
    sc = scene()
    T = np.array([0.13801177, 0.28819722])       # the quick preset's steady temperatures
    ini = Initial(axis_temperatures=[[1.6 * t, 0.6 * t] for t in T])
    p = replace(ar.PRESETS["quick"], points=16, resolution=TINY)
    assert np.isinf(p.low_cap)
    bad = ar.relax(sc, 1.0, output_times=[0.0, 1.0], preset=replace(p, low_cap=0.0),
                   initial=ini)
    assert int(bad["status"]) == 2 and "steps collapsed" in bad.attrs["message"]
    ds = ar.relax(sc, 1.0, output_times=[0.0, 0.5, 1.0], preset=p, initial=ini)
    assert int(ds["status"]) == 0, ds.attrs["message"]
    Tk = ds["temperature_axis_t"].values
    gap = np.abs(Tk[..., 0] - Tk[..., 1])
    assert np.all(gap[-1] < 0.5 * gap[0]) and np.all(np.diff(gap, axis=0) < 0)  # 0.03, 0.28
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    assert np.max(np.abs(ds["momentum_t"].values)) < 1e-13


@pytest.mark.slow
def test_low_cap_switch_ends_on_the_steady_solution():
    """low_cap = 1 collision time from T_k = (0.2, 0.1), (0.4, 0.2) at N = 16: a step lands on
    the switch, then the grids' own cap; the end at t = 30 is the steady solution of the same
    grids (measured 60 steps, 26 s CPU, T_i,k within 4.6e-10; with the low cap throughout
    1.2e-4 off). The switch is fragile: after 0.3 collision times at N = 12 the steps
    collapse at the switch."""
    sc = scene()
    drv = an.driving(sc)
    p = replace(ar.PRESETS["quick"], points=16, resolution=TINY, low_cap=1.0)
    ini = Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)))
    ds = ar.relax(sc, 30.0, output_times=[0.0, 10.0, 30.0], preset=p, initial=ini)
    assert int(ds["status"]) == 0, ds.attrs["message"]
    stats = json.loads(ds.attrs["relax_stats"])
    assert stats["low_cap_until"] == pytest.approx(stats["collision_time"], rel=1e-12)
    assert np.array_equal(ds["t"].values, [0.0, 10.0, 30.0])
    grids = ar.relax_grids(sc, drv, ar.start_of(sc, ini), p)
    th = np.array([[m * s * s / 2 for s in g.thermal_speed] for g, m in zip(grids, sc.masses)])
    dr = np.array([g.centre for g in grids])
    sol = an.solve_on(sc, drv, th, dr, 16, 6.5, TINY, an.maxwellian_start(sc, th, dr), 1e-10)
    assert sol.result.converged
    want = np.array([m["temperature_axis"] for m in sol.moments])
    assert np.max(np.abs(ds["temperature_axis_t"].values[-1] - want)) < 1e-7


def test_rate_is_nan_for_states_that_are_not_positive():
    """The integrator rejects a step whose stage leaves f <= 0 anywhere (scipy's Runge-Kutta
    error norm is NaN then)."""
    sc = scene()
    drv = an.driving(sc)
    st = ar.start_of(sc, Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2))))
    p = replace(ar.PRESETS["quick"], points=12, resolution=TINY)
    grids = ar.relax_grids(sc, drv, st, p)
    rate = CartesianRate(sc, drv, grids, TINY)
    f = np.exp(ar.initial_y(grids, st))
    r = rate(0.0, f)
    assert np.all(np.isfinite(r)) and rate.evals == 1
    for g, ri in zip(grids, rate.split(r)):            # the discrete mass rate is round-off
        assert abs(g.weight * ri.sum()) < 1e-15 * g.weight * np.abs(ri).sum() * ri.size
    for bad in (-1e-30, 0.0, np.inf, np.nan):
        f2 = f.copy()
        f2[0] = bad
        assert np.all(np.isnan(rate(0.0, f2)))


def test_momentum_gauge_recovers_from_a_wild_multiplier():
    sc = scene()
    drv = an.driving(sc)
    st = ar.start_of(sc, Initial(axis_temperatures=((0.15, 0.15), (0.3, 0.3)),
                                 drift=((0.1, 0.0), (0.0, 0.02))))
    p = replace(ar.PRESETS["quick"], points=12, resolution=TINY)
    grids = ar.relax_grids(sc, drv, st, p)
    y = ar.initial_y(grids, st)
    rate = CartesianRate(sc, drv, grids, TINY)
    rate.law = momentum_law(sc, drv, rate.momentum(rate.physical(y, 0.0)))
    good = rate.physical(y, 1.0)
    rate.lam = np.array([1e3, -1e3])                        # as left by an overflowing iterate
    again = rate.physical(y, 1.0)
    assert all(np.allclose(a, b, rtol=0, atol=1e-9) for a, b in zip(good, again))
    assert np.max(np.abs(rate.momentum(again) - rate.law(1.0))) < 1e-14


def test_implicit_steps_relax_a_perturbed_steady_state():
    """kinetic.anisotropic_implicit (BDF2 in f, Newton-Krylov steps): an anisotropic, drifting
    perturbation of the discrete steady state decays towards it; mass exact, the total
    momentum on the friction law (to the step's local error before the projection)."""
    from kinetic import anisotropic_implicit as im
    from kinetic.anisotropic_relax_loop import record
    sc = scene()
    drv = an.driving(sc)
    th, dr = an.start_state(sc, drv)
    sol = an.solve_on(sc, drv, th, dr, 12, 6.5, TINY, an.maxwellian_start(sc, th, dr), 1e-10)
    rate = CartesianRate(sc, drv, sol.grids, TINY)
    us = []
    for g, a in zip(sol.grids, sol.u):
        X, Y = g.mesh
        s = g.thermal_speed[0]
        us.append(a + 0.02 * (X ** 2 - Y ** 2) / s ** 2 + 0.02 * X / s)
    P0 = rate.momentum(im._renormalise(sol.grids, us, rate.n))
    rate.law = momentum_law(sc, drv, P0)
    y0 = np.concatenate([a.ravel() for a in us])
    recs, u, t, stats, status, msg = im.integrate_implicit(
        rate, y0, 1.0, np.array([0.0, 1.0]), im.ImplicitSettings(),
        lambda uu, tt: record(sc, rate, uu, tt))
    assert status == 0, msg
    want = np.array([m["temperature_axis"] for m in sol.moments])
    d0 = np.max(np.abs(recs[0].temperature_axis - want))
    d1 = np.max(np.abs(recs[-1].temperature_axis - want))
    assert d0 > 5e-3 and d1 < 0.3 * d0
    assert np.max(np.abs(recs[-1].mass_residual)) < 1e-14
    assert np.max(np.abs(recs[-1].momentum - rate.law(1.0))) < 1e-14 * abs(P0[0]) + 1e-16
    assert stats["momentum_projection"] < 1e-2 * abs(P0[0])


@pytest.mark.slow
def test_dense_output_cuts_the_steps_of_many_output_times():
    """quick from T_k = (0.2, 0.1), (0.4, 0.2) to t = 3 at the 101 output times of ``kinetic
    relax``: with ``dense`` the steps no longer land on every output time (measured 13 steps,
    215 operator calls, 10.8 s CPU against 102 steps, 1226 calls, 60.7 s), the series within
    6.8e-7 relative in T_i,k and 8.2e-7 in a2 of the landed run."""
    sc = scene()
    ini = Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)))
    times = np.linspace(0.0, 3.0, 101)
    runs = {d: ar.relax(sc, 3.0, output_times=times, initial=ini,
                        preset=replace(ar.PRESETS["quick"], dense=d)) for d in (False, True)}
    for ds in runs.values():
        assert int(ds["status"]) == 0, ds.attrs["message"]
    a, b = (runs[d]["temperature_axis_t"].values for d in (False, True))
    assert np.max(np.abs(a - b) / a) < 1e-5
    assert np.max(np.abs(runs[False]["a2_t"].values - runs[True]["a2_t"].values)) < 1e-5
    calls = [json.loads(runs[d].attrs["relax_stats"])["evals"] for d in (False, True)]
    assert calls[1] < 0.3 * calls[0], calls
