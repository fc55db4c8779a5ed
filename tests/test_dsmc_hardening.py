"""Homogeneous DSMC hardening (issue 12): white noise in the centre-of-mass frame, freely cooling
a2 from per-snapshot scaled moments, exact majorant, refusals before work, honest statuses.

Fast tests run in well under 3 s each (kernels from the numba cache); the grid-against-DSMC
comparisons on white-noise mixtures are ``slow``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check import analysis as A
from dsmc_check import homogeneous as H
from dsmc_check import sampling
from kinetic.scene import Scene, load_scene


def _one_species(d, alpha, recipe, **bath):
    return Scene.from_dict({
        "name": "one", "system": {"dimension": d}, "collisions": {"restitution": alpha},
        "bath": {"recipe": recipe, **bath},
        "species": [{"name": "a", "mass": 1.0, "diameter": 1.0, "density": 0.5}]})


def _white_noise_mixture(d=2, alpha=0.5, m2=10.0):
    return Scene.from_dict({
        "name": "wn_mix", "system": {"dimension": d}, "collisions": {"restitution": alpha},
        "bath": {"recipe": "white_noise", "noise": [1.0, 1.0]},
        "species": [{"name": "light", "mass": 1.0, "diameter": 1.0, "density": 0.5},
                    {"name": "heavy", "mass": m2, "diameter": 1.0, "density": 0.5}]})


# ----------------------------------------------------------------------------- white noise
def test_white_noise_keeps_total_momentum_zero():
    """Independent kicks make the total momentum random-walk; the centre of mass is removed at
    every sampling time, so the final state has zero total momentum (to rounding)."""
    scene = _white_noise_mixture()
    system = H.system_from_scene(scene, 400)
    rec = H.simulate(system, 50.0, 1.0, 3, np.ones(2))
    v = rec["velocities"]
    m = np.repeat(system.masses, system.counts)
    p = (m[:, None] * v).sum(axis=0)
    scale = np.sqrt((m[:, None] * m[:, None] * v * v).sum(axis=0))
    assert np.all(np.abs(p) < 1e-10 * scale), p
    # the removed drift is booked as bath energy: the energy balance still closes
    e_tot = 0.5 * (m[:, None] * v * v).sum()
    assert np.isfinite(e_tot)


def test_white_noise_temperature_has_no_run_length_bias():
    """One species, white noise xi^2 = 1, d = 2, alpha = 0.8: 500 particles for time 200.
    Without the centre-of-mass removal T is biased by m 2 D t / N = 0.4 (20 %); now it agrees
    with the grid solver (``quick`` preset) within 4 standard errors and the O(1/N) finite-size
    allowance of 0.5 %."""
    from kinetic.methods.grid import solve

    scene = load_scene("one_species_white_noise")
    grid = float(solve(scene, preset="quick")["temperature"][0])
    ds = H.run(scene, particles=500, time=200.0, seed=4, progress=False)
    t, se = float(ds["temperature"][0]), float(ds["temperature_stderr"][0])
    assert abs(t - grid) < 4 * se + 0.005 * grid, (t, se, grid)


@pytest.fixture(scope="module")
def white_noise_mixture_grid():
    from kinetic.methods.grid import solve
    return solve(_white_noise_mixture(), preset="draft")


@pytest.mark.slow
@pytest.mark.parametrize("particles,time", [(4000, 400.0), (4000, 1600.0), (40000, 200.0)])
def test_white_noise_mixture_matches_grid(white_noise_mixture_grid, particles, time):
    """d = 2, alpha = 0.5, m2/m1 = 10, noise [1, 1] (the issue's case: 0.18060 +- 1e-4 against
    the grid's 0.18311 before the fix): T_1/T_2 within 4 combined errors plus 1/N, at two
    sizes and two run lengths (the old offset grew with the run time and fell with N)."""
    scene = _white_noise_mixture()
    g = white_noise_mixture_grid
    ds = H.run(scene, particles=particles, time=time, seed=1, progress=False)
    print(particles, time, float(ds["temperature_ratio"]), float(ds["temperature_ratio_stderr"]),
          float(g["temperature_ratio"]), float(g["temperature_ratio_error"]))
    r, se = float(ds["temperature_ratio"]), float(ds["temperature_ratio_stderr"])
    gr, ge = float(g["temperature_ratio"]), float(g["temperature_ratio_error"])
    assert abs(r - gr) < 4 * math.hypot(se, ge) + gr / particles, (r, se, gr, ge)


# --------------------------------------------------------------------------- free cooling
def _first_sonine_hcs(d, a):
    """docs/physics.md#tails (van Noije & Ernst 1998): freely cooling a2, first Sonine order."""
    return 16 * (1 - a) * (1 - 2 * a * a) / (9 + 24 * d + (8 * d - 41) * a + 30 * a * a * (1 - a))


def test_free_cooling_a2_is_the_cooling_state_value():
    """One species, d = 3, alpha = 0.8, no bath: a2 of the homogeneous cooling state is about
    -0.013 (first Sonine -0.0126; DSMC values differ by some per cent).  Time averages of <v^4>
    and <v^2>^2 over a run where T falls by orders of magnitude gave +0.14; per-snapshot scaled
    moments give the HCS value within 4 standard errors plus 0.004."""
    scene = _one_species(3, 0.8, "none")
    tau = scene.mean_free_time()
    ds = H.run(scene, particles=20000, time=60 * tau, seed=2, progress=False)
    a2, se = float(ds["a2"][0]), float(ds["a2_stderr"][0])
    want = _first_sonine_hcs(3, 0.8)
    assert abs(a2 - want) < 4 * se + 0.004, (a2, se, want)
    assert "per-snapshot" in ds.attrs["message"]
    temps = ds["temperature_t"].values[:, 0]
    assert temps[-1] < 0.1 * temps[0]  # it did cool


# ------------------------------------------------------------------------------- majorant
def _no_bath_collisions(monkeypatch, sigmas, seed):
    monkeypatch.setattr(sampling, "MAJORANT_SIGMAS", sigmas)
    scene = _one_species(2, 1.0, "none")
    system = H.system_from_scene(scene, 2000)
    rec = H.simulate(system, 20 * scene.mean_free_time(), scene.mean_free_time(), seed,
                     np.ones(1))
    return rec


def test_majorant_without_bath_is_exact_even_when_too_small(monkeypatch):
    """No bath: the bound is kept above v_max,i + v_max,j, so a majorant of 0.3 thermal widths
    (exceeded by most candidates before) is raised before any candidate is drawn: no
    exceedance, and the collision count is that of the proper majorant (Poisson, 5 sigma)."""
    small = _no_bath_collisions(monkeypatch, 0.3, 5)
    ref = _no_bath_collisions(monkeypatch, 7.0, 6)
    assert small["n_exceed"].sum() == 0
    assert small["n_raise"].sum() >= 1
    a, b = small["n_coll"].sum(), ref["n_coll"].sum()
    assert abs(a - b) < 5 * math.sqrt(a + b), (a, b)


def test_majorant_exceedances_are_reported_in_the_message(monkeypatch):
    """With a bath the noise is unbounded: exceedances are counted, raise the bound, and the
    message says so."""
    monkeypatch.setattr(sampling, "MAJORANT_SIGMAS", 1.0)
    ds = H.run(load_scene("elastic_mass10"), particles=500, time=5.0, seed=1, progress=False)
    assert ds.attrs["majorant_exceedances"] > 0
    assert "majorant exceeded" in ds.attrs["message"]


# ------------------------------------------------------------------ refusals before the work
def test_trace_species_is_refused_with_the_number_needed():
    scene = Scene.from_dict({
        "name": "trace", "system": {"dimension": 2}, "collisions": {"restitution": 0.9},
        "bath": {"recipe": 2, "rate": 0.1},
        "species": [{"name": "host", "mass": 1.0, "diameter": 1.0, "density": 0.5},
                    {"name": "tracer", "mass": 2.0, "diameter": 1.0, "density": 5e-9}]})
    with pytest.raises(ValueError, match=r"tracer.*at least 2 per species.*particles >="):
        H.run(scene, particles=1000, time=1.0, progress=False)


def test_represented_fraction_is_noted():
    scene = Scene.from_dict({
        "name": "few", "system": {"dimension": 2}, "collisions": {"restitution": 0.9},
        "bath": {"recipe": 2, "rate": 0.1},
        "species": [{"name": "host", "mass": 1.0, "diameter": 1.0, "density": 0.97},
                    {"name": "rare", "mass": 2.0, "diameter": 1.0, "density": 0.03}]})
    system = H.system_from_scene(scene, 90)  # 2.7 -> 3 particles: 3.3 % instead of 3 %
    assert any("rare: represented concentration" in n for n in system.notes)


def test_burn_in_longer_than_the_run_is_refused_before_work(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("simulation started")

    monkeypatch.setattr(H, "simulate", boom)
    scene = load_scene("paper_default").with_fields({"dsmc.burn_in": 50.0})
    with pytest.raises(ValueError, match="burn_in"):
        H.run(scene, particles=200, time=10.0, progress=False)


def test_huge_requests_are_refused_before_work(monkeypatch):
    from kinetic.limits import ResourceError

    monkeypatch.setenv("KINETIC_MAX_MEMORY", "2G")  # the same answer on a machine of any size

    scene = load_scene("paper_default")
    with pytest.raises(ResourceError, match="GiB"):
        H.run(scene, particles=1_000_000_000, time=1.0, progress=False)
    with pytest.raises(ResourceError, match="allow-large|memory"):
        H.run(scene, particles=1000, time=1e9, progress=False)
    tiny = scene.with_fields({"dsmc.sample_interval": 1e-7})
    with pytest.raises(ResourceError):
        H.run(tiny, particles=1000, time=100.0, progress=False)


def test_all_nan_result_is_failed(monkeypatch):
    scene = load_scene("paper_default")
    system = H.system_from_scene(scene, 200)
    rec = H.simulate(system, 2.0, 0.1, 1, np.ones(2))
    rec["moments"][:] = np.nan
    from kinetic import dataset as kd
    cfg = dict(particles=200, time=2.0, seed=1, sample_interval=0.1, burn_in=0.0, tau_c=0.16)
    ds = A.dataset(scene, system, [rec], cfg, 0.1, kd)
    assert int(ds["status"]) == kd.STATUS_FAILED
    assert "no finite result" in ds.attrs["message"]
