"""Per-axis bath temperatures and constant forces in the homogeneous DSMC (docs/physics.md#anisotropy).

Without collisions each component is an exact Ornstein-Uhlenbeck process with drift: mean
velocity ``F/(m beta)``, variance ``T_k/m`` per axis.  With collisions, momentum is exchanged
only between particles, so the total momentum balance ``sum_i N_i m_i u_i = sum_i N_i F_i / beta``
(recipe 2) holds whatever the collisions do.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check import homogeneous as H
from dsmc_check import kernels as K
from kinetic.scene import Scene


def _system(beta=0.5, forces=((0.4, -0.1), (0.0, 0.3)), tk=(1.6, 0.4), n=4000, alpha=0.9):
    m = np.array([1.0, 3.0])
    return H.build_system(2, m, [1.0, 1.0], [0.5, 0.5], np.full((2, 2), alpha),
                          np.full(2, beta), beta * np.mean(tk) / m, n,
                          axis_temperatures=tk, forces=np.array(forces))


def test_general_bath_update_is_the_exact_propagator():
    """One step of ou_advance_general from a fixed velocity: mean e v + u (1 - e), variance
    (T_k/m)(1 - e^2) per axis (5 sigma on 20000 draws)."""
    beta, m, dt = 0.7, 2.0, 0.9
    tk = np.array([1.5, 0.5])
    u = np.array([0.3, -0.2])
    n = 20000
    state = np.zeros((n, 3))
    state[:, 0] = 1.0
    state[:, 1] = -2.0
    rs = K.seed_state(np.random.SeedSequence(3))
    ki, wi, fi = K.ziggurat_tables()
    sq = np.sqrt(tk / m)
    for a in range(n):
        K.ou_advance_general(state, a, dt, beta, sq, u, m, rs, ki, wi, fi)
    e = math.exp(-beta * dt)
    mean = np.array([1.0, -2.0]) * e + u * (1 - e)
    var = tk / m * (1 - e * e)
    got_m = state[:, :2].mean(axis=0)
    got_v = state[:, :2].var(axis=0)
    assert np.all(np.abs(got_m - mean) < 5 * np.sqrt(var / n)), (got_m, mean)
    assert np.all(np.abs(got_v / var - 1) < 5 * math.sqrt(2 / n)), (got_v, var)


def test_without_collisions_drift_and_axis_temperatures_are_exact():
    system = _system()
    system.kpair[:] = 0.0  # no collisions: the bath and the force alone
    beta = 0.5
    rec = H.simulate(system, 100.0, 1.0, 7, np.ones(2))
    k0 = 20  # 10 relaxation times 1/beta
    u = rec["drift_t"][k0:].mean(axis=0)
    want_u = system.forces / (system.masses[:, None] * beta)
    t_axis = system.masses[:, None] * rec["axis_t"][k0:].mean(axis=0)
    n_eff = (100 - k0) * beta / 2  # samples 1 apart, correlation time 1/beta: tau_int = 1/beta
    for i in range(2):
        su = np.sqrt(system.axis_temperatures / system.masses[i] / system.counts[i] / n_eff)
        assert np.all(np.abs(u[i] - want_u[i]) < 5 * su), (u[i], want_u[i])
        st = system.axis_temperatures * math.sqrt(2 / system.counts[i] / n_eff)
        assert np.all(np.abs(t_axis[i] - system.axis_temperatures) < 5 * st), t_axis[i]


def test_collisions_conserve_momentum_under_forces():
    """Recipe 2, forces on both species, inelastic collisions: d P/dt = sum F - beta P, so the
    stationary total momentum is sum_i N_i F_i / beta exactly; the species drifts differ from
    F_i/(m_i beta) (mutual friction) but their mass-weighted sum does not."""
    beta = 0.5
    system = _system(beta=beta, n=3000)
    rec = H.simulate(system, 60.0, 0.5, 11, np.ones(2))
    k0 = 40
    p = (system.counts[:, None] * system.masses[:, None] * rec["drift_t"][k0:]).sum(axis=1)
    want = (system.counts[:, None] * system.forces).sum(axis=0) / beta
    p_mean = p.mean(axis=0)
    # P relaxes as exp(-beta t): tau_int = 1/(beta dt) samples, stderr = std sqrt(2 tau_int / n)
    sd = p.std(axis=0) * math.sqrt(2.0 / (beta * 0.5 * p.shape[0])) + 1e-9
    assert np.all(np.abs(p_mean - want) < 6 * sd), (p_mean, want, sd)
    assert rec["n_coll"].sum() > 10000
    # the light species is slowed by the heavy one: its drift is not the free value
    u_free = system.forces[0] / (system.masses[0] * beta)
    assert abs(rec["drift_t"][k0:, 0, 0].mean() - u_free[0]) > 0.05


def test_scene_with_axis_temperatures_and_force_outputs_them():
    scene = Scene.from_dict({
        "name": "aniso", "system": {"dimension": 2}, "collisions": {"restitution": 1.0},
        "bath": {"recipe": 2, "rate": 1.0, "temperature": [1.5, 0.5]},
        "species": [{"name": "a", "mass": 1.0, "diameter": 1.0, "density": 0.5,
                     "force": [0.2, 0.0]},
                    {"name": "b", "mass": 2.0, "diameter": 1.0, "density": 0.5}]})
    ds = H.run(scene, particles=2000, time=40.0, seed=1, progress=False)
    assert ds["temperature_axis"].dims == ("species", "axis")
    assert ds["drift_velocity"].shape == (2, 2)
    tax = ds["temperature_axis"].values
    assert np.all(tax[:, 0] > tax[:, 1])  # the hot axis stays hotter
    u = ds["drift_velocity"].values
    assert u[0, 0] > 0.05 and u[1, 0] > 0.0  # b is dragged along by a
    res = ds["energy_residual"].values
    se = ds["energy_residual_stderr"].values
    assert np.all(np.abs(res) < 5 * se + 0.01), (res, se)


def test_force_without_friction_is_refused():
    with pytest.raises(ValueError, match="friction"):
        H.build_system(2, [1.0], [1.0], [0.5], [[0.8]], [0.0], [0.5], 100,
                       forces=[[0.1, 0.0]])
