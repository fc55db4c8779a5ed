"""Relaxation in time on the Cartesian (anisotropic, d = 2) grids: kinetic.anisotropic_relax.

The gauge (mass per species and total momentum exact to round-off, the momentum law of the
bath friction, docs/physics.md#anisotropy), a start at the steady solution staying there, and
the scene checks. The isotropisation of an anisotropic start does not work yet (the grid's edge
nodes fill and the run fails within a fraction of a collision time): a strict xfail, slow.
"""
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
    y = ar.initial_y(grids, st, p)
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
    """Start at the Newton-Krylov steady state on the same grids: nothing moves."""
    sc = scene()
    drv = an.driving(sc)
    th, dr = an.start_state(sc, drv)
    sol = an.solve_on(sc, drv, th, dr, 16, 6.5, TINY, an.maxwellian_start(sc, th, dr), 1e-10)
    assert sol.result.converged
    y0 = np.concatenate([u.ravel() for u in sol.u])
    p = replace(ar.PRESETS["quick"], points=16, resolution=TINY)
    ds = integrate(sc, drv, sol.grids, y0, 20.0, np.linspace(0.0, 20.0, 5), p, "quick", None,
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
    assert ds["f2d_t"].shape == (5, 2, 16, 16)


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


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the edge nodes of the fixed Cartesian grid fill and the "
                   "BDF run fails (known, not solved)")
def test_anisotropic_start_isotropises():
    sc = scene()
    p = replace(ar.PRESETS["quick"], points=16, resolution=TINY)
    ds = ar.relax(sc, 30.0, output_times=[0.0, 30.0], preset=p,
                  initial=Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2))))
    assert int(ds["status"]) == 0, ds.attrs["message"]
    Tk = ds["temperature_axis_t"].values
    assert np.all(np.abs(Tk[-1, :, 0] - Tk[-1, :, 1]) < 1e-3)
