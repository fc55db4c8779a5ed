"""Short anisotropic relaxations on tiny Cartesian grids (kinetic.anisotropic_relax, explicit
Runge-Kutta on f): mass per species exact to round-off at every output time, the total
momentum of a drift-free start 0, the steps landing on the output times, the start's
anisotropy decaying; from a drifting start the momentum on its exact friction law; the same
drifting start on grids with the steady solver's extrapolation cap, where the steps collapse,
failing fast (status 2 within a few operator calls)."""
import json
from dataclasses import replace

import numpy as np

from kinetic import anisotropic_relax as ar
from kinetic.anisotropic import driving
from kinetic.anisotropic_relax_rate import CartesianRate
from kinetic.dataset import STATUS_FAILED
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.scene import load_scene
from kinetic.scene.initial import Initial

TINY = CartesianResolution(partner=3, panel_width=1.5, partner_range=5.0, angles=8, impact=2)
TIMES = [0.0, 0.05, 0.1, 0.2]
DRIFTING = Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)), drift=((0.1, -0.05), (0.0, 0.02)))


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


def test_drifting_start_momentum_on_its_law():
    """With the grids' cap of the extrapolated ln f at the lowest boundary value
    (anisotropic_relax.RelaxGrid; with the grid's own cap the steps collapse at t = 2.2e-7)."""
    _, ds = _run(DRIFTING)
    assert int(ds["status"]) == 0, ds.attrs["message"]
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    P, law = ds["momentum_t"].values, ds["momentum_law_t"].values
    assert np.max(np.abs(P[0])) > 1e-3                       # a drifting start
    assert np.max(np.abs(P - law)) < 1e-15
    stats = json.loads(ds.attrs["relax_stats"])
    # what the gauge removed: the integrator's error on P (the law is linear: small)
    assert 0.0 <= stats["max_momentum_projection"] < 1e-8
    assert stats["steps"] > 0 and stats["evals"] >= 6 * stats["steps"]


#: an anisotropic start (T_x = 1.6 T_i, T_y = 0.6 T_i of the closure's T_i, rounded) whose
#: steps collapse at t = 0 on 14^2 grids with their own extrapolation cap
COLLAPSING = Initial(axis_temperatures=((0.22, 0.08), (0.46, 0.17)))


def test_collapsing_steps_fail_fast():
    """A start whose steps collapse on grids with their own extrapolation cap (low_cap = 0):
    the run stops at the first trial step below 1e-8 collision times, status 2, the message
    naming t, the step and the reason. Before the fail-fast checks a collapsing run took 75
    steps, 712 operator calls and 11 s CPU to scipy's 'step size too small' at trial steps of
    5e-22 (the drifting start, which since the local bound on the extrapolation beyond the
    grid, kernels.cartesian, no longer collapses: it reaches t = 0.2 in 7 steps); this one
    stops after ~20 calls, 0.6 s CPU."""
    sc = load_scene("paper_default")
    p = replace(ar.PRESETS["quick"], points=14, resolution=TINY, method="RK45", low_cap=0.0)
    st = ar.start_of(sc, COLLAPSING)
    grids = ar.relax_grids(sc, driving(sc), st, p)
    CartesianRate(sc, driving(sc), grids, TINY)(0.0, np.exp(ar.initial_y(grids, st)))  # compiled
    ds = ar.relax(sc, TIMES[-1], output_times=TIMES, preset=p, initial=COLLAPSING)
    assert int(ds["status"]) == STATUS_FAILED
    msg = ds.attrs["message"]
    assert "steps collapsed: trial step" in msg and "of the shortest collision time" in msg, msg
    assert "failed at t = 0" in msg, msg
    stats = json.loads(ds.attrs["relax_stats"])
    assert 0.1 < stats["collision_time"] < 1.0
    assert stats["evals"] < 200, stats
    assert stats["cpu_time"] < 8.0, stats
    assert ds["t"].values[-1] < 1e-6                  # the last state recorded
    # the rejected-in-a-row limit alone also stops it
    q = replace(p, min_step=1e-30, max_rejected=3)
    ds = ar.relax(sc, TIMES[-1], output_times=TIMES, preset=q, initial=COLLAPSING)
    assert int(ds["status"]) == STATUS_FAILED
    assert "3 rejected trial steps in a row" in ds.attrs["message"], ds.attrs["message"]
    assert json.loads(ds.attrs["relax_stats"])["cpu_time"] < 20.0


def test_dense_output_records_agree_with_landed_steps():
    """``dense``: the states at the output times from the method's dense output (the steps do
    not land on them), each gauged: the same times, mass exact, the momentum on its law, and
    the observables within the integrator's tolerance of a run whose steps land on every output
    time, with fewer steps where the output times are denser than the steps."""
    sc = load_scene("paper_default")
    times = np.linspace(0.0, 0.2, 21)
    runs = {}
    for dense in (False, True):
        p = replace(ar.PRESETS["quick"], points=12, resolution=TINY, method="RK45", dense=dense)
        runs[dense] = ar.relax(sc, 0.2, output_times=times, preset=p, initial=DRIFTING)
    landed, ds = runs[False], runs[True]
    assert int(ds["status"]) == 0, ds.attrs["message"]
    assert np.array_equal(ds["t"].values, times)
    assert np.max(np.abs(ds["mass_residual_t"].values)) < 1e-14
    assert np.max(np.abs(ds["momentum_t"].values - ds["momentum_law_t"].values)) < 1e-15
    assert np.all(ds["f2d_t"].values > 0)
    d = np.abs(ds["temperature_axis_t"].values - landed["temperature_axis_t"].values)
    assert np.max(d / landed["temperature_axis_t"].values) < 1e-4
    assert np.max(np.abs(ds["a2_t"].values - landed["a2_t"].values)) < 1e-4
    s_dense, s_landed = (json.loads(x.attrs["relax_stats"]) for x in (ds, landed))
    assert s_dense["dense_outputs"] >= 1
    assert s_dense["steps"] < s_landed["steps"], (s_dense, s_landed)
    assert json.loads(ds.attrs["solver_settings"])["dense_output"] is True
