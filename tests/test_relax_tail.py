"""The relaxation integrator's two shortcuts (kinetic.relax_vars, kinetic.relax_tail): f as the
unknown at filling nodes, with its transformed exact Jacobian, and the linear tail near the
steady state, which must agree with the plain BDF run and refuse states far from the steady
state."""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from kinetic.relax_start import start_state
from kinetic.relax_tail import linear_tail
from kinetic.relax_vars import MixedRate, filling_nodes
from kinetic.relaxation import PRESETS, KineticRate, _initial_y, relax
from kinetic.scene import Scene


def _mixture(alpha=0.5):
    return Scene.from_dict({
        "name": "tail_test", "system": {"dimension": 2, "collision_time": 0.5},
        "collisions": {"restitution": alpha}, "bath": {"recipe": 2, "rate": 1.0,
                                                       "temperature": 1.0},
        "species": [{"name": "a", "mass": 1.0, "diameter": 1.0, "density": 0.5},
                    {"name": "b", "mass": 2.0, "diameter": 1.0, "density": 0.5}]})


def _rate(scene, temps):
    p = PRESETS["quick"]
    grids, _, _, y = _initial_y(scene, start_state(scene, temps, p.tail_depth), p, False)
    return KineticRate(scene, grids, p.resolution, False), y


def test_mixed_unknowns_have_the_exact_jacobian():
    """dz'/dz of the mixed unknowns (z = f on the filling nodes) against central differences;
    the map z <-> y is a bijection on positive f."""
    rate, y = _rate(_mixture(), [2.0, 0.4])
    F = filling_nodes(rate, y)
    assert 0 < F.sum() < F.size          # a hot-cold start fills some nodes and drains others
    mr = MixedRate(rate, F)
    z = mr.to_z(y)
    np.testing.assert_allclose(mr.to_y(z), y, rtol=0, atol=1e-12)
    J = mr.jac(0.0, z)
    # rows where f is above 1e-12 of its species' peak: deeper, r = G / f is round-off
    # of G over a tiny f, and central differences there are noise
    rows = np.concatenate([yi - yi.max() > np.log(1e-12) for yi in np.split(
        y, np.cumsum([g.points for g in rate.grids])[:-1])])
    for k in list(np.nonzero(F)[0][:3]) + list(np.nonzero(~F)[0][:3]):
        h = 1e-6 * abs(z[k]) if F[k] else 1e-6
        e = np.zeros_like(z)
        e[k] = h
        col = (mr(0.0, z + e) - mr(0.0, z - e)) / (2 * h)
        np.testing.assert_allclose(J[rows, k], col[rows], rtol=2e-3,
                                   atol=1e-6 * np.abs(col[rows]).max())
    assert not mr.positive(np.where(F, -1.0, z)) and mr.positive(z)


def test_linear_tail_is_refused_far_from_the_steady_state():
    """Far from the steady state (the hot-cold start) the quadratic remainder is large: no tail,
    or a remainder bound above half the tolerance.  (That it is accepted near the steady state is
    checked by the next test, which finds it used.)"""
    rate, y = _rate(_mixture(), [3.0, 0.2])
    tail, _, err = linear_tail(rate, y, 0.0, 1e-5)
    assert tail is None and (err is None or err >= 0.5)


def test_linear_tail_agrees_with_the_plain_integrator():
    """The same relaxation with and without the linear tail (tail_threshold = 0): T_i(t) agree
    at every output time to the integrator's tolerance, and the tail was used."""
    scene = _mixture()
    p = dataclasses.replace(PRESETS["quick"], tail_resize=False)   # the same grids for both
    times = np.linspace(0.0, 12.0, 13)
    a = relax(scene, 12.0, output_times=times, preset=p, initial=[2.0, 0.5])
    b = relax(scene, 12.0, output_times=times, preset=dataclasses.replace(p, tail_threshold=0.0),
              initial=[2.0, 0.5])
    assert "tail" in json.loads(a.attrs["relax_stats"])
    assert "tail" not in json.loads(b.attrs["relax_stats"])
    # no regrid loop (a grid-end margin once sent this start into 1648 regrids at t = 0.28)
    assert json.loads(a.attrs["relax_stats"])["regrids"] < 10
    ta, tb = a["temperature_t"].values, b["temperature_t"].values
    assert np.max(np.abs(ta / tb - 1)) < 20 * p.atol, np.max(np.abs(ta / tb - 1))
    assert int(a.iterations) < int(b.iterations)


def test_relaxation_with_the_shortcuts_keeps_mass_and_positivity():
    """A strongly inelastic hot-cold start (filling nodes from the floor): status ok, mass
    exact and f > 0 at every output time."""
    ds = relax(_mixture(0.3), 1.0, output_times=np.linspace(0, 1.0, 5), preset="quick",
               initial=[4.0, 0.1])
    assert int(ds.status) == 0
    assert np.all(np.abs(ds["mass_residual_t"].values) < 1e-12)
    assert np.all(ds["f_t"].values > 0)


def test_relaxation_ends_on_grids_of_its_steady_state_whatever_the_path():
    """Two relaxations of one scene along different regrid paths (other start, other regrid
    factor: 2 and 5 regrids) end on grids sized by the same steady state, so their ends agree
    far below the grid error (without the tail's resizing they differed by 7e-4 at quick, the
    grids of their last regrids: reach 8.54 against 8.45)."""
    scene = _mixture()
    ends, reach = [], []
    for start, factor in (([2.0, 0.5], 2.0), ([3.0, 0.2], 1.6)):
        p = dataclasses.replace(PRESETS["quick"], regrid_factor=factor)
        ds = relax(scene, 30.0, output_times=[0.0, 30.0], preset=p, initial=start, errors=False)
        assert int(ds.status) == 0
        log = json.loads(ds.attrs["relax_stats"])["regrid_log"]
        assert log[-1][1] == "grids of the steady state"
        ends.append(ds["temperature"].values)
        reach.append([c for _, _, c in json.loads(ds.attrs["final_grids"])])
    np.testing.assert_allclose(ends[0], ends[1], rtol=1e-4)
    np.testing.assert_allclose(reach[0], reach[1], rtol=1e-2)
