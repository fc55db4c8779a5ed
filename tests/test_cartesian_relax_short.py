"""Short anisotropic relaxations on tiny Cartesian grids (kinetic.anisotropic_relax, explicit
Runge-Kutta on f): mass per species exact to round-off at every output time, the total
momentum of a drift-free start 0, the steps landing on the output times, the start's
anisotropy decaying; from a drifting start (slow, a strict xfail: the steps collapse) the
momentum on its exact friction law."""
from dataclasses import replace

import numpy as np
import pytest

from kinetic import anisotropic_relax as ar
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.scene import load_scene
from kinetic.scene.initial import Initial

TINY = CartesianResolution(partner=3, panel_width=1.5, partner_range=5.0, angles=8, impact=2)
TIMES = [0.0, 0.05, 0.1, 0.2]


def _run(initial, method="RK45"):
    sc = load_scene("paper_default")
    p = replace(ar.PRESETS["quick"], points=12, resolution=TINY, method=method)
    return sc, ar.relax(sc, TIMES[-1], output_times=TIMES, preset=p, initial=initial)


def test_drift_free_start_mass_exact_momentum_zero():
    _, ds = _run(Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2))))
    assert int(ds["status"]) == 0, ds.attrs["message"]
    assert np.array_equal(ds["t"].values, TIMES)              # the steps land on them
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    # momentum scale sum_i n_i sqrt(m_i T_i) ~ 0.1: zero to round-off
    assert np.max(np.abs(ds["momentum_t"].values)) < 1e-15
    Tk = ds["temperature_axis_t"].values
    gap = np.abs(Tk[:, :, 0] - Tk[:, :, 1])
    assert np.all(np.diff(gap, axis=0) < 0)                   # the anisotropy decays
    assert np.all(ds["f2d_t"].values > 0)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="from a drifting anisotropic start the steps collapse at "
                   "t ~ 2e-7 (N = 12): stage states with relative rates |df/dt| / f up to 1e23 "
                   "at tail nodes (known, not solved)")
def test_drifting_start_momentum_on_its_law():
    _, ds = _run(Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)),
                          drift=((0.1, -0.05), (0.0, 0.02))))
    assert int(ds["status"]) == 0, ds.attrs["message"]
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    P, law = ds["momentum_t"].values, ds["momentum_law_t"].values
    assert np.max(np.abs(P[0])) > 1e-3                       # a drifting start
    assert np.max(np.abs(P - law)) < 1e-15
    import json
    stats = json.loads(ds.attrs["relax_stats"])
    # what the gauge removed: the integrator's error on P (the law is linear: small)
    assert 0.0 <= stats["max_momentum_projection"] < 1e-8
    assert stats["steps"] > 0 and stats["evals"] >= 6 * stats["steps"]
