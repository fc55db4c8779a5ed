"""Error bars of the Cartesian relaxation's time series (kinetic.anisotropic_relax_error): the
companion on coarser grids, the variables and their round trip through netCDF, the switch, the
command line, and (slow) that the bars of the quick preset cover its error against a finer
relaxation."""
import json
from dataclasses import replace

import numpy as np
import pytest

import kinetic.cli as cli
from kinetic import anisotropic_relax as ar
from kinetic.anisotropic_relax_error import SERIES, companion_preset
from kinetic.dataset import open_dataset, write_dataset
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.relax_error import SAFETY
from kinetic.scene import load_scene
from kinetic.scene.initial import Initial

TINY = CartesianResolution(partner=3, panel_width=1.5, partner_range=5.0, angles=8, impact=2)
TIMES = [0.0, 0.1, 0.2]
START = Initial(axis_temperatures=((0.2, 0.1), (0.4, 0.2)))      # the README example's start


def tiny(points=16):
    return replace(ar.PRESETS["quick"], points=points, resolution=TINY, method="RK45")


@pytest.fixture(scope="module")
def runs():
    sc = load_scene("paper_default")
    p = tiny()
    with_bars = ar.relax(sc, TIMES[-1], output_times=TIMES, preset=p, initial=START,
                         errors=True)
    without = ar.relax(sc, TIMES[-1], output_times=TIMES, preset=p, initial=START)
    comp = ar.relax(sc, TIMES[-1], output_times=TIMES, preset=companion_preset(p),
                    initial=START)
    return with_bars, without, comp


def test_companion_preset():
    assert companion_preset(ar.PRESETS["quick"]).points == 12
    assert companion_preset(ar.PRESETS["draft"]).points == 24
    q = companion_preset(ar.PRESETS["quick"])
    assert q.resolution == ar.PRESETS["quick"].resolution and q.atol == ar.PRESETS["quick"].atol
    assert companion_preset(tiny(12)) is None


def test_error_variables_exist_positive_and_round_trip(runs, tmp_path):
    ds, _, _ = runs
    assert int(ds.status) == 0, ds.attrs["message"]
    for name in SERIES:
        e = ds[f"{name}_error"]
        assert e.dims == ds[name].dims, name
        assert np.all(np.isfinite(e.values)) and np.all(e.values > 0), name
        assert e.attrs["long_name"] == f"error estimate of {ds[name].attrs['long_name']}"
        assert e.attrs["units"] == ds[name].attrs["units"]
        assert "12 points" in e.attrs["comment"], e.attrs["comment"]
        assert "kinetic.anisotropic_relax_error" in e.attrs["comment"]
    assert ds.drift_velocity_t_error.attrs["reference"] == ds.drift_velocity_t.attrs["reference"]
    info = json.loads(ds.attrs["error_companion"])
    assert info["points"] == 12 and info["status"] == 0 and info["evals"] > 0
    assert info["method"] == "RK45" and 0 < info["cpu_fraction"] < 5 and info["cpu_time"] > 0
    write_dataset(ds, tmp_path / "r.nc")
    back = open_dataset(tmp_path / "r.nc")
    for name in SERIES:
        np.testing.assert_array_equal(back[f"{name}_error"].values, ds[f"{name}_error"].values)
        assert back[f"{name}_error"].attrs == ds[f"{name}_error"].attrs
    assert back.attrs["error_companion"] == ds.attrs["error_companion"]


def test_bars_from_the_companion(runs):
    """The bar at t > 0 is at least SAFETY times the difference from the companion run alone,
    and the temperatures' relative bar at least the tolerance."""
    ds, _, comp = runs
    assert int(comp.status) == 0
    atol = companion_preset(tiny()).atol
    for name in SERIES:
        x, xc, e = ds[name].values, comp[name].values, ds[f"{name}_error"].values
        assert np.all(e[1:] >= SAFETY * np.abs(x - xc)[1:] * (1 - 1e-12)), name
        assert np.all(e[0] >= SAFETY * np.abs(x - xc)[0] * (1 - 1e-12)), name
    T, eT = ds.temperature_axis_t.values, ds.temperature_axis_t_error.values
    assert np.all(eT >= atol * np.abs(T) * (1 - 1e-12))
    # the grid's difference, not the tolerance, sets the bars of T_i,k here
    assert np.max(eT[1:] / np.abs(T[1:])) > 100 * atol


def test_switch_leaves_the_run_unchanged(runs):
    ds, without, _ = runs
    assert not [n for n in without.data_vars if n.endswith("_t_error")]
    assert "error_companion" not in without.attrs
    for v in without.data_vars:
        if v != "wall_time":
            assert np.array_equal(ds[v].values, without[v].values, equal_nan=True), v


def test_no_coarser_grid_gives_nan_with_the_reason():
    sc = load_scene("paper_default")
    ds = ar.relax(sc, 0.1, output_times=[0.0, 0.1], preset=tiny(12), initial=START,
                  errors=True)
    assert int(ds.status) == 0
    for name in SERIES:
        assert np.all(np.isnan(ds[f"{name}_error"].values)), name
        assert "no coarser grid than 12 points" in ds[f"{name}_error"].attrs["comment"]
    assert "error_companion" not in ds.attrs


ANISO = ["relax", "paper_default", "--time", "0.2", "--outputs", "3", "--no-progress",
         "--set", "initial.axis_temperatures=[[0.2,0.1],[0.4,0.2]]"]


def test_cli_prints_the_bars_and_skips_them(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(ar.PRESETS, "quick", tiny())
    assert cli.main(ANISO + ["-o", str(tmp_path / "a.nc")]) == 0
    text = capsys.readouterr().out
    ds = open_dataset(tmp_path / "a.nc")
    T, e = ds.temperature_axis_t.values[-1], ds.temperature_axis_t_error.values[-1]
    assert f"({T[0, 0]:.6g} ± {e[0, 0]:.1g}, {T[0, 1]:.6g} ± {e[0, 1]:.1g})" in text, text
    assert "T_i(t = 0.2) = " in text and "largest relative error bar" in text, text
    assert cli.main(ANISO + ["--no-error-bars", "-o", str(tmp_path / "b.nc")]) == 0
    text = capsys.readouterr().out
    line = [x for x in text.splitlines() if x.startswith("T_i,k (x, y)")]
    assert len(line) == 1 and "±" not in line[0], text
    assert line[0].endswith("; no error bars (skipped (--no-error-bars))"), line
    assert "T_i(t = " not in text
    ds = open_dataset(tmp_path / "b.nc")
    assert "temperature_axis_t_error" not in ds and "error_companion" not in ds.attrs


def test_companion_takes_the_fewest_points_that_hold_the_start():
    """3/4 of the points where their grids hold the start and the end, else more; none when
    no coarser grid does (the reason in the bars' comment)."""
    sc = load_scene("paper_default").with_field(
        "initial.axis_temperatures", [[0.3, 0.15], [0.6, 0.3]]).with_field(
        "bath.temperature", [1.5, 0.5])
    drv, st = ar.driving(sc), ar.start_of(sc)

    def fits(cp):
        try:
            ar.relax_grids(sc, drv, st, cp)
        except ValueError:
            return False
        return True
    assert not fits(tiny(12)) and fits(tiny(13))          # measured: 0.71 and 0.77 nodes
    assert companion_preset(tiny(16), fits).points == 13
    assert companion_preset(tiny(13), fits) is None
    ds = ar.relax(sc, 0.05, output_times=[0.0, 0.05], preset=tiny(13), errors=True)
    assert "no grid of 12 points holds the start and the end" in (
        ds.temperature_axis_t_error.attrs["comment"])
    assert np.all(np.isnan(ds.temperature_axis_t_error.values))


@pytest.mark.slow
def test_quick_bars_cover_the_error_against_a_finer_relaxation():
    """The README example's start to t = 1: quick (16 points) with its bars against 28 points
    at quick's quadrature and rtol 1e-6; every bar at least the error (measured to t = 3 in
    tests/benchmarks/cartesian_relax_error.py)."""
    sc = load_scene("paper_default").with_field("initial.axis_temperatures",
                                                [[0.2, 0.1], [0.4, 0.2]])
    times = np.linspace(0.0, 1.0, 11)
    ds = ar.relax(sc, 1.0, output_times=times, preset="quick", errors=True)
    ref = ar.relax(sc, 1.0, output_times=times, preset=replace(
        ar.PRESETS["quick"], points=28, rtol=1e-6, atol=1e-8))
    assert int(ds.status) == 0 and int(ref.status) == 0
    assert json.loads(ds.attrs["error_companion"])["points"] == 12
    for name in SERIES:
        err = np.abs(ds[name].values - ref[name].values)
        bar = ds[f"{name}_error"].values
        assert np.all(bar >= err), (name, float(np.min(bar / np.maximum(err, 1e-300))))
    # not trivially: the temperatures' error is well above the tolerance
    assert np.max(np.abs(ds.temperature_axis_t.values - ref.temperature_axis_t.values)) > 1e-4
