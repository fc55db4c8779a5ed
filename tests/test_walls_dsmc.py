"""Walled box under gravity with collisions (the engine's "walls" mode, walled_driver, profiles).

Exact checks of docs/spatial.md#exact-checks: the barometric equilibrium with elastic collisions and the
mass-aware thermal wall; the exact energy bookkeeping (wall input + collisional change = change of
the mechanical energy, per batch); the steady-state balance wall power = dissipation within the
errors; particle numbers and confinement; the elastic harmonic wall of tiny amplitude.
"""
from __future__ import annotations

import math

import numpy as np
import pytest


from kinetic.scene import Scene, SceneError  # noqa: E402
from dsmc_check.spatial import profiles as P  # noqa: E402
from dsmc_check.spatial.walled_driver import run_walled, walled_dataset  # noqa: E402


def walled_scene(alpha=1.0, wall=None, masses=(0.5, 2.0), numbers=(100, 100), box=(6.0, 10.0),
                 gravity=1.0, diameter=1.0, bath=None):
    d = {
        "name": "walled_test",
        "system": {"dimension": 2},
        "space": {"box": list(box), "boundaries": ["periodic", "walls"], "gravity": gravity,
                  "bottom_wall": wall or {"kind": "thermal", "temperature": 4.0},
                  "top_wall": {"kind": "elastic"}},
        "collisions": {"restitution": alpha},
        "bath": bath or {"recipe": "none"},
        "species": [{"name": f"s{i}", "mass": m, "diameter": diameter, "number": n}
                    for i, (m, n) in enumerate(zip(masses, numbers))],
    }
    return Scene.from_dict(d)


def _barometric_density(edges, lam, ly, total, area):
    """Mean density per bin of ``total`` particles distributed as exp(-y/lam) on [0, ly]."""
    cdf = (1 - np.exp(-edges / lam)) / (1 - np.exp(-ly / lam))
    return total * np.diff(cdf) / (area * np.diff(edges))


def _check_equilibrium(scene, res, tw, zmax=4.5, t_tol=0.03):
    pr = res["profiles"]
    edges = pr["edges"]
    ly = scene.space.box[-1]
    area = scene.space.box[0]
    for i, sp in enumerate(scene.species):
        ref = _barometric_density(edges, tw / (sp.mass * 1.0), ly, sp.number, area)
        z = (pr["density"][i] - ref) / pr["density_err"][i]
        assert np.all(np.abs(z) < zmax), (i, np.round(z, 1))
        # the temperature profile: T_w everywhere (pooled over heights and per bin)
        ok = np.isfinite(pr["temperature_err"][i])
        zt = (pr["temperature"][i][ok] - tw) / pr["temperature_err"][i][ok]
        assert np.all(np.abs(zt) < zmax), (i, np.round(zt, 1))
        w = pr["density"][i] * np.diff(edges)
        tmean = np.nansum(w * pr["temperature"][i]) / np.nansum(w)
        assert tmean == pytest.approx(tw, rel=t_tol)


def test_barometric_equilibrium_elastic_mass_aware_wall():
    """alpha = 1, mass-aware thermal floor at T_w, elastic top: n_i ~ exp(-m_i g y/T_w) and
    T_i(y) = T_w for both species (z-scores against batch-means errors below 4.5)."""
    tw = 4.0
    scene = walled_scene(alpha=1.0)
    res = run_walled(scene, particles=1000, time=150.0, burn_in=20.0, dt=0.02,
                     sample_every=5, bins=12, bin_ratio=2.0, seed=3)
    _check_equilibrium(scene, res, tw, t_tol=0.04)
    assert res["outside"] == 0


@pytest.mark.slow
def test_barometric_equilibrium_long_with_pdfs():
    """Longer run: the same within 2% pooled, and Maxwellian strip pdfs (unit-variance component
    pdfs equal the Gaussian to 5% within 2 standard deviations; a2 = 0 in the bulk)."""
    tw = 4.0
    scene = walled_scene(alpha=1.0, numbers=(200, 200))
    res = run_walled(scene, particles=4000, time=600.0, burn_in=30.0, dt=0.02,
                     sample_every=5, bins=12, bin_ratio=2.0, seed=4,
                     strips=(0.0, 1.0, 3.0, 10.0))
    _check_equilibrium(scene, res, tw, t_tol=0.02)
    w, pdf = res["pdf_w"], res["pdf"]
    gauss = np.exp(-0.5 * w ** 2) / math.sqrt(2 * math.pi)
    core = np.abs(w) < 2.0
    np.testing.assert_allclose(pdf[core], gauss[core], rtol=0.05)
    pr = res["profiles"]
    dense = pr["density_err"] < 0.05 * pr["density"]
    assert np.all(np.abs(pr["a2"][dense]) < 4 * pr["a2_err"][dense] + 0.02)


def test_energy_bookkeeping_numbers_and_confinement():
    """Inelastic mixture, thermal floor: per batch, wall input + collisional change = change of
    the total mechanical energy (exact up to rounding); nobody leaves; numbers per species fixed."""
    scene = walled_scene(alpha=0.8, numbers=(100, 100))
    res = run_walled(scene, particles=600, time=40.0, burn_in=5.0, dt=0.02, sample_every=5,
                     bins=10, seed=5)
    tb = res["batch_time"]
    de = np.diff(res["mech_energy"], axis=0).sum(axis=1)
    booked = (res["wall_power"].sum(axis=1) - res["dissipation"].sum(axis=1)) * tb
    scale = res["mech_energy"].sum(axis=1).max()
    np.testing.assert_allclose(booked, de, atol=1e-9 * scale)
    assert res["outside"] == 0
    counts = res["sums"][..., 0].sum(axis=(0, 1, 3))       # per species over all snapshots
    n_snap = res["snaps"].sum()
    np.testing.assert_array_equal(counts, res["n_sim"] * n_snap)
    assert np.all(res["dissipation"] > 0)


@pytest.mark.slow
def test_steady_state_wall_power_equals_dissipation():
    """The paper's thermal-wall setup (reduced run): mean wall power = mean dissipation within
    three batch-means errors of their difference."""
    from kinetic.scene import load_scene

    res = run_walled(load_scene("paper_wall_thermal"), particles=1000, time=200.0,
                     burn_in=50.0, dt=0.01, seed=6)
    diff = res["wall_power"].sum(axis=1) - res["dissipation"].sum(axis=1)
    err = diff.std(ddof=1) / math.sqrt(diff.size)
    assert abs(diff.mean()) < 3 * err + 1e-3 * res["wall_power"].sum(axis=1).mean()


def test_harmonic_elastic_tiny_amplitude_with_collisions():
    """Elastic collisions, alpha_w = 1, A = 1e-3, a gas at T = 4: the wall injects no net
    energy: the mean energy per wall collision is below 1e-3 T (a wall at rest gives 0; the
    random kicks are ~ 2 m v_y V_w ~ 1e-3 T each and average out)."""
    scene = walled_scene(alpha=1.0, wall={"kind": "harmonic", "amplitude": 1e-3,
                                          "frequency": 2.0, "restitution": 1.0})
    res = run_walled(scene, particles=600, time=40.0, burn_in=0.0, dt=0.02, sample_every=5,
                     bins=10, seed=8, start_temperature=4.0)
    per_hit = res["wall_power"].sum() / res["wall_rate"].sum()
    assert res["wall_rate"].sum() * res["batch_time"] > 1000
    assert abs(per_hit) < 1e-3 * 4.0
    assert res["flags"][0] == 0
    assert res["outside"] == 0
    # the collisional change of the total energy is rounding only (alpha = 1)
    assert np.all(np.abs(res["dissipation"].sum(axis=1)) * res["batch_time"]
                  < 1e-9 * res["mech_energy"].sum(axis=1).max())


def test_dataset_has_profiles():
    scene = walled_scene(alpha=0.9)
    res = run_walled(scene, particles=300, time=10.0, burn_in=1.0, dt=0.02, sample_every=5,
                     bins=8, seed=9)
    ds = walled_dataset(scene, res)
    for v in ("density_profile", "temperature_profile", "temperature_axis_profile",
              "temperature_ratio_profile", "a2_profile", "strip_pdf", "wall_power",
              "dissipation", "centre_of_mass_height", "density_max_height"):
        assert v in ds, v
    assert ds["density_profile"].dims == ("species", "height")
    assert int(ds["status"]) == 0
    harm = walled_scene(alpha=0.9, wall={"kind": "harmonic", "amplitude": 0.5,
                                         "frequency": 3.0, "restitution": 0.9})
    res = run_walled(harm, particles=300, time=10.0, burn_in=1.0, dt=0.02, sample_every=5,
                     bins=8, seed=9, phases=4, start_temperature=2.0)
    ds = walled_dataset(harm, res)
    assert ds["density_phase_profile"].shape == (4, 2, 8)
    # the phase-resolved profiles average back to the time-averaged one (snapshot-weighted)
    w = res["snaps"].sum(axis=0)
    back = (ds["density_phase_profile"].values * w[:, None, None]).sum(axis=0) / w.sum()
    np.testing.assert_allclose(back, ds["density_profile"].values, rtol=1e-12)


def test_height_edges_and_density_peak():
    e = P.height_edges(10.0, 5, 4.0)
    w = np.diff(e)
    assert e[0] == 0 and e[-1] == 10.0 and w[-1] / w[0] == pytest.approx(4.0)
    with pytest.raises(ValueError, match="ratio"):
        P.height_edges(10.0, 5, 0.5)
    y = np.linspace(0, 4, 41)
    assert P.density_peak(y, -(y - 1.234) ** 2) == pytest.approx(1.234, abs=1e-9)


@pytest.mark.parametrize("change, match", [
    ({"space": {"bottom_wall": {"kind": "thermal"}}}, "space.bottom_wall.temperature: missing"),
    ({"space": {"bottom_wall": {"kind": "harmonic", "amplitude": 1.0}}},
     "space.bottom_wall.frequency: missing"),
    ({"space": {"bottom_wall": {"kind": "harmonic", "amplitude": 6.0, "frequency": 2.0}}},
     "space.bottom_wall.amplitude"),
    ({"space": {"bottom_wall": {"kind": "thermal", "temperature": 2.0, "frequency": 2.0}}},
     "space.bottom_wall.frequency"),
    ({"space": {"top_wall": {"kind": "thermal", "temperature": 2.0}}}, "space.top_wall.kind"),
    ({"space": {"boundaries": "periodic", "bottom_wall": None, "top_wall": None}},
     "space.gravity"),
    ({"bath": {"recipe": 2, "rate": 0.1}}, "bath.recipe"),
])
def test_scene_validation(change, match):
    base = walled_scene().to_dict()
    for table, sub in change.items():
        for k, v in sub.items():
            if v is None:
                base[table].pop(k, None)
            else:
                base[table][k] = v
    with pytest.raises(SceneError, match=match.replace(".", r"\.")):
        Scene.from_dict(base)
