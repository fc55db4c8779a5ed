"""Relaxation of undriven mixtures (bath recipe "none", kinetic.relaxation's cooling frame).

A two-temperature start T_i = (3, 0.2) relaxes in the cooling frame with f itself at the filling
nodes of the cold species' tail (f down to 1e-90 next to ln f ~ 1 elsewhere) and the dense row
and column of ln lambda; Newton's linear systems are solved scaled by f at those nodes
(kinetic.relax_bdf, ``lu_scale``). Unscaled, the quick preset took 1942 steps, 9007 evaluations
and 964 Jacobians to t = 1 (masses 1 and 2, alpha = 0.8). Late times: T_1/T_2 at the HCS ratio
of kinetic.cooling.solve_hcs, Haff's law with t_0 from the HCS cooling rate; T_i(t) against the
seed-averaged DSMC (docs/physics.md#cooling-state).
"""
import json

import numpy as np
import pytest

from kinetic.relax_bdf import RelaxBDF
from kinetic.relaxation import relax
from kinetic.scene import Scene

pytestmark = pytest.mark.physics


def undriven(masses=(1.0, 2.0), alpha=0.8):
    return Scene.from_dict({
        "name": "undriven_mixture", "system": {"dimension": 2},
        "collisions": {"restitution": alpha}, "bath": {"recipe": "none", "temperature": 1.0},
        "species": [{"name": f"s{k}", "mass": m, "diameter": 1.0, "density": 0.5}
                    for k, m in enumerate(masses)]})


@pytest.mark.parametrize("masses", [(1.0, 2.0), (0.5, 5.0)])
def test_two_temperature_mixture_takes_few_steps(masses):
    """Quick preset to t = 1 from T_i = (3, 0.2): measured 97 / 111 steps, 176 / 190
    evaluations, 6 / 11 Jacobians (masses (1, 2) / (0.5, 5)); the stall took 1942 steps."""
    ds = relax(undriven(masses), 1.0, output_times=[0.0, 1.0], preset="quick",
               initial=[3.0, 0.2], errors=False)
    assert int(ds.status) == 0, ds.attrs["message"]
    stats = json.loads(ds.attrs["relax_stats"])
    assert stats["steps"] < 250 and stats["evals"] < 500 and stats["jacs"] < 40, stats
    assert np.abs(ds.mass_residual_t.values).max() < 1e-13
    T = ds.temperature_t.values
    x = np.array([0.5, 0.5])
    assert T[-1] @ x < T[0] @ x and T[-1, 0] < T[0, 0] and T[-1, 1] > T[0, 1]


def test_scaled_newton_solves_are_the_same_solution():
    """RelaxBDF with ``lu_scale`` (the linear systems solved as W (W^-1 A W)^-1 W^-1 b) follows
    the same solution as without: the scaling changes rounding only. A stiff linear system with
    components of sizes 1 and 1e-30 coupled by a dense row."""
    n = 6
    rng = np.random.default_rng(3)
    size = np.array([1.0, 1.0, 1e-10, 1e-20, 1e-30, 1.0])
    K = -np.diag(np.linspace(1.0, 1e4, n)) + 0.1 * rng.standard_normal((n, n))
    K[-1, :] = rng.standard_normal(n)
    K[-1, -1] = -1.0
    A = K * (size[:, None] / size[None, :])        # the same dynamics in scaled unknowns

    def f(t, y):
        return A @ y

    y0 = size * (1.0 + rng.random(n))
    atol = 1e-8 * size
    runs = []
    for scale in (None, lambda y: size):
        s = RelaxBDF(f, 0.0, y0, 1.0, jac_with_rhs=lambda t, y: (A @ y, A), rtol=1e-12,
                     atol=atol, first_step=1e-4, lu_scale=scale)
        while s.status == "running":
            s.step()
        assert s.status == "finished"
        runs.append(s.y)
    np.testing.assert_allclose(runs[1] / size, runs[0] / size, atol=1e-6)


def _hcs_reference(scene, preset):
    from kinetic.cooling import solve_hcs

    h = solve_hcs(scene, preset=preset)
    assert int(h.status) == 0, h.attrs["message"]
    k = float(h.cooling_rate.values[0]) / np.sqrt(float(h.temperature.values @
                                                         scene.concentrations))
    return float(h.temperature_ratio), float(h.temperature_ratio_error), k


@pytest.mark.slow
def test_late_times_hcs_ratio_and_haff_law():
    """Quick preset to t = 100 with error bars: for t >= 50, T_1/T_2 equals the HCS ratio of
    solve_hcs at the same preset within the relaxation's bar (measured: 0.895126 against
    0.896158, bar 5.1e-3); zeta(t) / sqrt(T(t)) is constant (7e-6) and 1.1e-4 from the HCS
    value; both T_i follow Haff's law T_i(t1) / (1 + (t - t1)/t0)^2 with t0 = 2 / zeta_HCS(T(t1))
    to 1.8e-4 (their bars: 1e-2)."""
    s = undriven()
    times = np.linspace(0.0, 100.0, 21)
    ds = relax(s, 100.0, output_times=times, preset="quick", initial=[3.0, 0.2])
    assert int(ds.status) == 0, ds.attrs["message"]
    assert np.abs(ds.mass_residual_t.values).max() < 1e-13
    ratio_hcs, ratio_hcs_err, k_hcs = _hcs_reference(s, "quick")
    late = times >= 50.0
    R = ds.temperature_ratio_t.values[late]
    R_err = ds.temperature_ratio_t_error.values[late]
    assert np.all(np.abs(R - ratio_hcs) < R_err + ratio_hcs_err), (R, ratio_hcs, R_err)
    T, T_err = ds.temperature_t.values[late], ds.temperature_t_error.values[late]
    Tm = T @ s.concentrations
    k = ds.frame_cooling_rate_t.values[late] / np.sqrt(Tm)
    assert np.ptp(k) / k.mean() < 1e-4
    assert abs(k.mean() / k_hcs - 1) < 1e-3, (k.mean(), k_hcs)
    t1 = times[late][0]
    t0 = 2.0 / (k_hcs * np.sqrt(Tm[0]))
    haff = T[0][None, :] / (1.0 + (times[late] - t1)[:, None] / t0) ** 2
    assert np.all(np.abs(T - haff) < T_err)
    assert np.abs(T / haff - 1).max() < 1e-3


@pytest.mark.slow
def test_two_temperature_mixture_against_dsmc():
    """Standard preset from T_i = (3, 0.2) against the DSMC mean over 6 seeds x 4000
    particles: within 4 of the DSMC's standard errors at every output time (measured: largest
    |z| 2.3, RMS 1.0 over the 40 values; the quick preset is 5-7 % off, inside its own bars of
    1-30 %)."""
    from dsmc_check.relaxation import relax_dsmc

    s = undriven()
    dsmc = relax_dsmc(s, 5.0, 0.25, seeds=6, particles=4000, initial=[3.0, 0.2])
    grid = relax(s, 5.0, output_times=dsmc.t.values, preset="standard", initial=[3.0, 0.2])
    assert int(grid.status) == 0, grid.attrs["message"]
    diff = grid.temperature_t.values - dsmc.temperature_t.values
    z = diff / dsmc.temperature_t_stderr.values
    assert np.abs(z).max() < 4.0, z
    assert np.all(np.abs(diff) < grid.temperature_t_error.values
                  + 4.0 * dsmc.temperature_t_stderr.values)
