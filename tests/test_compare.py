"""kinetic.compare: method dimension, harmonised uncertainties, table, netCDF round trip, CLI."""
from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from kinetic.cli import main
from kinetic.compare import COMMON, compare, format_table, stack_methods, uncertainty
from kinetic.dataset import STATUS_FAILED, open_dataset, write_dataset
from kinetic.api import solve_or_fail as compute
from kinetic.scene import load_scene


@pytest.fixture(scope="module")
def scene():
    return load_scene("paper_default")


@pytest.fixture(scope="module")
def cmp(scene):
    """closure + grid (draft) + a short, small DSMC: seconds."""
    return compare(scene, preset="draft", particles=1000, time=8.0, seed=7)


def test_method_dimension_and_shared_variables(cmp):
    assert list(cmp["method"].values) == ["closure", "grid", "dsmc"]
    for v in COMMON + ("status", "wall_time", "speed_pdf", "component_pdf"):
        assert "method" in cmp[v].dims, v
    assert cmp.temperature.dims == ("method", "species")
    assert cmp.speed_pdf.dims == ("method", "species", "c_bin")
    # DSMC histograms next to the grid pdfs on the same bins
    g = cmp.speed_pdf.sel({"method": "grid"})
    d = cmp.speed_pdf.sel({"method": "dsmc"})
    assert np.all(np.isfinite(g)) and np.all(np.isfinite(d))
    assert np.all(np.isnan(cmp.speed_pdf.sel({"method": "closure"})))
    assert "speed_counts" in cmp and "f" in cmp and cmp.f.attrs["method"] == "grid"
    assert cmp.attrs["method"] == "compare"


def test_uncertainty_mapping(scene, cmp):
    src = json.loads(cmp.attrs["stderr_source"])
    assert set(src) == {"closure", "grid", "dsmc"} and "batch" in src["dsmc"]
    se = cmp.temperature_stderr
    assert np.all(np.isnan(se.sel({"method": "closure"})))
    assert np.all(se.sel({"method": "dsmc"}) > 0)
    # grid: its own *_error (the draft preset's coarse-grid correction)
    grid = compute(scene, "grid", preset="draft")
    np.testing.assert_allclose(se.sel({"method": "grid"}), uncertainty(grid, "temperature"))
    assert np.all(np.isfinite(uncertainty(grid, "temperature")))


def test_deviations_consistent(cmp):
    g = cmp.temperature_ratio.sel({"method": "grid"})
    d = cmp.temperature_ratio.sel({"method": "dsmc"})
    c = cmp.temperature_ratio.sel({"method": "closure"})
    s = np.hypot(cmp.temperature_ratio_stderr.sel({"method": "grid"}),
                 cmp.temperature_ratio_stderr.sel({"method": "dsmc"}))
    np.testing.assert_allclose(cmp.temperature_ratio_z, (g - d) / s)
    np.testing.assert_allclose(cmp.temperature_ratio_closure_deviation, 100 * (c - g) / g)
    # closure and grid are close on this scene (a few tenths of a percent)
    assert abs(float(cmp.temperature_ratio_closure_deviation)) < 2.0


def test_table(cmp):
    t = format_table(cmp)
    for text in ("T[light]", "T[heavy]", "T_1/T_2", "a2[light]", "a3[heavy]", "(g-d)/se",
                 "(c-g)/g", "wall time [s]", "closure", "grid", "dsmc"):
        assert text in t, text


def test_netcdf_round_trip(cmp, tmp_path):
    p = tmp_path / "cmp.nc"
    write_dataset(cmp, p)
    back = open_dataset(p)
    assert list(back["method"].values) == ["closure", "grid", "dsmc"]
    for v in cmp.data_vars:
        if np.issubdtype(cmp[v].dtype, np.number):
            xr.testing.assert_allclose(back[v], cmp[v])
    assert format_table(back) == format_table(cmp)


def test_failed_method_is_recorded(scene):
    """Elastic collisions with white noise have no steady state: both methods fail, the
    failure is recorded with its reason, and the compare goes on."""
    heated = scene.with_fields({"bath.recipe": "white_noise", "bath.noise": [1, 1],
                                "collisions.restitution": 1.0})
    ds = compare(heated, methods=("closure", "grid"), preset="draft")
    assert np.all(ds.status.values == STATUS_FAILED)
    assert "grid" in ds.attrs["message"] and "closure" in ds.attrs["message"]
    assert "failed" in format_table(ds)


def test_stack_two_methods_without_dsmc(scene):
    ds = stack_methods({"closure": compute(scene, "closure"),
                        "grid": compute(scene, "grid", preset="draft")})
    assert "temperature_z" not in ds and "temperature_closure_deviation" in ds


def test_cli(tmp_path, capsys):
    out = tmp_path / "c.nc"
    rc = main(["compare", "paper_default", "--methods", "closure,grid", "--preset", "draft",
               "--set", "collisions.restitution=0.8", "-o", str(out)])
    text = capsys.readouterr().out
    assert rc == 0 and "T_1/T_2" in text and out.is_file()
    assert open_dataset(out).attrs["method"] == "compare"
    assert main(["compare", "--methods", "closure,nope"]) == 2
    assert "error:" in capsys.readouterr().err
    assert main(["compare", "--preset", "ultra", "--methods", "closure"]) == 2


@pytest.mark.slow
def test_acceptance_grid_vs_dsmc_default_scene(scene):
    """Grid and DSMC within 3 combined standard errors on T_1/T_2 and a2
    of both species (standard preset, default DSMC run)."""
    ds = compare(scene)
    assert np.all(ds.status.values == 0), ds.attrs["message"]
    assert abs(float(ds.temperature_ratio_z)) < 3
    assert np.all(np.abs(ds.a2_z.values) < 3)
