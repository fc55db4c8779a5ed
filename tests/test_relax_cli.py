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
