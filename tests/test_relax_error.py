"""Error bars of the relaxation's time series (kinetic.relax_error): the companion relaxation on a
coarser grid, the variables and their round trip, the bars' construction, and (slow) that they
cover the error against a finer relaxation."""
import json
from dataclasses import replace

import numpy as np
import pytest

from kinetic.dataset import open_dataset, write_dataset
from kinetic.relax_error import SAFETY, SERIES, companion_preset, series_errors
from kinetic.relaxation import PRESETS, relax
from kinetic.scene import Scene, load_scene

NAMES = ("temperature_t", "temperature_ratio_t", "a2_t", "a3_t", "cooling_rate_t")


def mixture(recipe=2):
    bath = {"recipe": recipe, "temperature": 1.0}
    if recipe == 2:
        bath["rate"] = 1.0
    return Scene.from_dict({
        "name": "relax_error_test", "system": {"dimension": 2, "collision_time": 0.5},
        "collisions": {"restitution": 0.5}, "bath": bath,
        "species": [{"name": "a", "mass": 1.0, "diameter": 1.0, "density": 0.5},
                    {"name": "b", "mass": 2.0, "diameter": 1.0, "density": 0.5}]})


TIMES = np.linspace(0.0, 0.6, 4)


@pytest.fixture(scope="module")
def quick_run():
    return relax(mixture(), 0.6, output_times=TIMES, preset="quick", initial=[2.0, 0.5])


@pytest.fixture(scope="module")
def draft_run():
    return relax(mixture(), 0.6, output_times=TIMES, preset="draft", initial=[2.0, 0.5])


def test_error_variables_exist_positive_finite(quick_run, tmp_path):
    ds = quick_run
    assert int(ds.status) == 0, ds.attrs["message"]
    for name in NAMES:
        e = ds[f"{name}_error"]
        assert e.dims == ds[name].dims
        assert np.all(np.isfinite(e.values)) and np.all(e.values > 0), name
        assert e.attrs["long_name"].startswith("error estimate of")
        assert e.attrs["units"] == ds[name].attrs["units"]
    assert ds.temperature_t_error.attrs["reference"] == ds.temperature_t.attrs["reference"]
    info = json.loads(ds.attrs["error_companion"])
    assert info["points"] == 12 and info["status"] == 0 and info["evals"] > 0
    write_dataset(ds, tmp_path / "r.nc")
    back = open_dataset(tmp_path / "r.nc")
    for name in NAMES:
        np.testing.assert_array_equal(back[f"{name}_error"].values, ds[f"{name}_error"].values)
        assert back[f"{name}_error"].attrs["long_name"] == ds[f"{name}_error"].attrs["long_name"]


def test_errors_shrink_with_the_preset(quick_run, draft_run):
    for name in NAMES:
        q, d = quick_run[f"{name}_error"].values, draft_run[f"{name}_error"].values
        assert d[1:].max() < 0.5 * q[1:].max(), (name, d.max(), q.max())


def test_no_errors_without_companion():
    s = mixture()
    ds = relax(s, 0.2, output_times=[0.0, 0.2], preset="quick", initial=[2.0, 0.5],
               errors=False)
    assert not [n for n in ds.data_vars if n.endswith("_error")]
    # 12 points: no coarser grid; the bars are NaN with the reason
    ds = relax(s, 0.2, output_times=[0.0, 0.2], preset=replace(PRESETS["quick"], points=12),
               initial=[2.0, 0.5])
    assert np.all(np.isnan(ds.temperature_t_error.values))
    assert "no coarser grid" in ds.temperature_t_error.attrs["comment"]


def test_cooling_frame_rate_has_an_error():
    ds = relax(mixture("none"), 0.4, output_times=[0.0, 0.2, 0.4], preset="quick",
               initial=[2.0, 0.5])
    e = ds.frame_cooling_rate_t_error.values
    assert np.all(np.isfinite(e)) and np.all(e > 0)


def test_companion_presets():
    c = companion_preset(PRESETS["standard"], "standard")
    assert c.points == 24 and c.resolution == PRESETS["draft"].resolution
    assert c.atol == PRESETS["standard"].atol
    assert companion_preset(PRESETS["draft"], "draft").points == 16
    assert companion_preset(PRESETS["quick"], "quick").points == 12
    custom = replace(PRESETS["standard"], points=30)
    assert companion_preset(custom, None).points == 20
    assert companion_preset(replace(custom, points=12), None) is None


def test_series_errors_construction():
    """A difference that crosses zero is covered by the later differences; t = 0 keeps its own
    (state moments); the rates' floor is atol times the run's largest |rate|."""
    t = np.array([0.0, 1.0, 2.0, 3.0])
    a2 = np.array([[0.0], [0.1], [0.2], [0.2]])
    a2c = a2 + np.array([[1e-9], [1e-3], [0.0], [2e-4]])      # zero crossing at t = 2
    zeta = np.array([[1.0, -2.0], [0.5, -0.5], [0.1, 0.0], [0.05, -0.05]])
    zc = zeta + 1e-3
    T = np.array([[2.0], [1.5], [1.2], [1.1]])
    e = series_errors(t, {"a2_t": a2, "cooling_rate_t": zeta, "temperature_t": T},
                      {"a2_t": a2c, "cooling_rate_t": zc, "temperature_t": T * (1 + 1e-4)},
                      atol=1e-5)
    np.testing.assert_allclose(e["a2_t"][:, 0], SAFETY * np.array([1e-9, 1e-3, 2e-4, 2e-4])
                               + 1e-5)
    np.testing.assert_allclose(e["temperature_t"][:, 0], T[:, 0] * (SAFETY * 1e-4 + 1e-5))
    assert np.all(e["cooling_rate_t"] >= 2e-5) and e["cooling_rate_t"][0, 0] > SAFETY * 1e-3
    # rates that vanish: the least scale is the floor, the bars stay finite
    z0 = zeta.copy()
    z0[3] = 0.0
    e0 = series_errors(t, {"cooling_rate_t": z0}, {"cooling_rate_t": z0 + 1e-3}, atol=1e-5)
    assert np.all(np.isfinite(e0["cooling_rate_t"]))
    assert set(e) <= set(SERIES)


def test_cli_line(quick_run):
    from kinetic.cli.relax import series_line
    line = series_line(quick_run)
    assert "largest relative error bar of T_i(t)" in line and "±" in line


@pytest.mark.slow
def test_bars_cover_the_error_against_a_finer_run():
    """paper_default from T_i = (3, 0.2) to t = 10: quick's and draft's bars hold |X - X_standard|
    at every output time (measured against fine to t = 30 in tests/benchmarks/relax_error.py)."""
    s = load_scene("paper_default")
    times = np.linspace(0.0, 10.0, 21)
    ref = relax(s, 10.0, output_times=times, preset="standard", initial=[3.0, 0.2],
                errors=False)
    for preset in ("quick", "draft"):
        ds = relax(s, 10.0, output_times=times, preset=preset, initial=[3.0, 0.2])
        for name in NAMES:
            err = np.abs(ds[name].values - ref[name].values)
            bar = ds[f"{name}_error"].values
            assert np.all(bar >= err), (preset, name, (bar / err).min())


def test_d3_bars_cover_the_start_rates_quadrature_error_and_the_ratio_propagates():
    """d = 3, hot and cold species (spheres_3d from T = (3, 0.2)): at t = 0 the state is exact
    and the cooling rates' error is the quadrature's alone, which the companion (same
    quadrature, same start) does not see; the bar at t = 0 must hold the difference to the
    standard quadrature's rates of the same start (quick is several % off there).  And the bar
    of T_1/T_2 is at least the propagated bars of T_1 and T_2."""
    from kinetic.relax_error import FINER, SAFETY_3D, safety_factor
    from kinetic.relax_rate import KineticRate
    from kinetic.relax_start import start_state
    from kinetic.relax_state import _initial_y, _record
    from kinetic.grid.presets import PRESETS as STEADY

    s = load_scene("spheres_3d")
    assert safety_factor(s) == SAFETY_3D and FINER["quick"] == "draft"
    ds = relax(s, 0.2, output_times=np.linspace(0, 0.2, 3), preset="quick", initial=[3.0, 0.2])
    assert int(ds.status) == 0, ds.attrs["message"]
    p = PRESETS["quick"]
    grids, _, _, y = _initial_y(s, start_state(s, [3.0, 0.2], p.tail_depth), p, False)
    exact = _record(s, KineticRate(s, grids, STEADY["standard"].resolution, False), y, 0.0)
    err0 = np.abs(ds.cooling_rate_t.values[0] - exact.cooling_rate)
    assert err0.max() > 1e-2 * np.abs(exact.cooling_rate).max()       # a real error to hold
    assert np.all(ds.cooling_rate_t_error.values[0] >= err0)
    assert "quadrature" in ds.cooling_rate_t_error.attrs["comment"]
    T, eT = ds.temperature_t.values, ds.temperature_t_error.values
    prop = ds.temperature_ratio_t.values * (eT[:, 0] / T[:, 0] + eT[:, 1] / T[:, 1])
    assert np.all(ds.temperature_ratio_t_error.values >= prop * (1 - 1e-12))
