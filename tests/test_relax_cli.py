"""`kinetic relax` on the command line: exit codes, the output file, the error-bar switch."""
import numpy as np

from kinetic import cli
from kinetic.dataset import open_dataset

ARGS = ["relax", "paper_default", "--time", "0.3", "--preset", "quick", "--outputs", "4",
        "--set", "initial.temperatures=[2.0,0.5]", "--no-progress"]


def test_relax_writes_series_with_error_bars(tmp_path, capsys):
    out = tmp_path / "r.nc"
    assert cli.main(ARGS + ["-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "largest relative error bar of T_i(t)" in text
    ds = open_dataset(out)
    assert ds["temperature_t"].shape == (4, 2)
    e = ds["temperature_t_error"].values
    assert np.all(np.isfinite(e)) and np.all(e > 0)
    # the start is the requested two-temperature state, the heavy species heats up
    assert np.allclose(ds["temperature_t"].values[0], [2.0, 0.5], rtol=1e-6)
    assert ds["temperature_t"].values[-1, 1] > 0.5


def test_relax_without_error_bars_skips_the_companion(tmp_path):
    out = tmp_path / "r.nc"
    assert cli.main(ARGS + ["--no-error-bars", "-o", str(out)]) == 0
    ds = open_dataset(out)
    assert "temperature_t" in ds and "temperature_t_error" not in ds
    assert "error_companion" not in ds.attrs


def test_relax_bad_time_is_refused(tmp_path, capsys):
    args = [a if a != "0.3" else "-1" for a in ARGS]
    assert cli.main(args + ["-o", str(tmp_path / "r.nc")]) == 2
    assert "--time" in capsys.readouterr().err
    assert not (tmp_path / "r.nc").exists()


# ------------------------------------------------------------------ anisotropic scenes (d = 2)
ANISO = ["relax", "paper_default", "--time", "0.2", "--outputs", "3", "--no-progress",
         "--set", "initial.axis_temperatures=[[0.2,0.1],[0.4,0.2]]"]


def _tiny_quick(monkeypatch):
    """The quick preset on a tiny grid (N = 12, the test quadrature, RK45): a fast CLI test."""
    from dataclasses import replace

    from kinetic import anisotropic_relax as ar
    from kinetic.operators.cartesian_collision import CartesianResolution
    tiny = CartesianResolution(partner=3, panel_width=1.5, partner_range=5.0, angles=8,
                               impact=2)
    p = replace(ar.PRESETS["quick"], points=12, resolution=tiny, method="RK45")
    monkeypatch.setitem(ar.PRESETS, "quick", p)
    return p


def test_relax_anisotropic_scene_runs_on_cartesian_grids(tmp_path, capsys, monkeypatch):
    import kinetic.cli.relax as cli_relax
    _tiny_quick(monkeypatch)
    written = []

    def keep(ds, *a, **k):
        written.append(ds)
        return write(ds, *a, **k)
    write = cli_relax.write_result
    monkeypatch.setattr(cli_relax, "write_result", keep)
    out = tmp_path / "a.nc"
    assert cli.main(ANISO + ["-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "T_i,k (x, y) at t = 0.2" in text and "no error bars" in text
    ds = open_dataset(out)
    assert ds.attrs["representation"] == "cartesian" and ds.attrs["mode"] == "relax"
    assert ds.attrs["preset"] == "quick" and int(ds["status"]) == 0
    Tk = ds["temperature_axis_t"].values
    assert Tk.shape == (3, 2, 2) and ds["f2d_t"].shape == (3, 2, 12, 12)
    # the requested start to the tiny grid's resolution (measured 0.7 % to 7 % off on N = 12)
    assert np.allclose(Tk[0], [[0.2, 0.1], [0.4, 0.2]], rtol=0.1, atol=0)
    assert np.all(np.abs(Tk[-1, :, 0] - Tk[-1, :, 1]) < np.abs(Tk[0, :, 0] - Tk[0, :, 1]))
    # the file holds the run's dataset (round trip)
    want = written[0]
    for v in want.data_vars:
        assert np.array_equal(ds[v].values, want[v].values, equal_nan=True), v
    assert np.array_equal(ds["t"].values, want["t"].values)
    assert ds.attrs["relax_stats"] == want.attrs["relax_stats"]
    assert ds.attrs["message"] == want.attrs["message"]


def test_relax_anisotropic_preset_that_fails_is_refused_before_work(tmp_path, capsys,
                                                                     monkeypatch):
    from kinetic import anisotropic_relax as ar

    def no_work(*a, **k):
        raise AssertionError("the relaxation started")
    monkeypatch.setattr(ar, "relax", no_work)
    for name in ("draft", "nonsense"):
        out = tmp_path / f"{name}.nc"
        assert cli.main(ANISO + ["--preset", name, "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"preset {name!r}" in err and "allowed are quick" in err, err
        assert not out.exists()


def test_relax_anisotropic_failed_run_exits_1(tmp_path, capsys, monkeypatch):
    """A start whose steps collapse on the tiny grid with its own extrapolation cap: status 2,
    exit 1, the file written with its message."""
    _tiny_quick(monkeypatch)
    from dataclasses import replace

    from kinetic import anisotropic_relax as ar
    monkeypatch.setitem(ar.PRESETS, "quick", replace(ar.PRESETS["quick"], low_cap=0.0,
                                                      method="RK45", points=14))
    out = tmp_path / "f.nc"
    args = ANISO[:-1] + ["initial.axis_temperatures=[[0.22,0.08],[0.46,0.17]]", "-o", str(out)]
    assert cli.main(args) == 1
    ds = open_dataset(out)
    assert int(ds["status"]) == 2
    assert "steps collapsed" in ds.attrs["message"]
