"""kinetic.plot: PNG figures of every kind of output; labels; local exponent; errors."""
from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from kinetic.cli import main  # noqa: E402
from kinetic.compare import stack_methods  # noqa: E402
from kinetic.dataset import write_dataset  # noqa: E402
from kinetic.api import solve_or_fail as compute  # noqa: E402
from kinetic.engines import SerialEngine  # noqa: E402
from kinetic.plot import label, local_exponent, plot_file  # noqa: E402
from kinetic.scene import load_scene  # noqa: E402
from kinetic.sweep import run_sweep, sweep_from_dict  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plots")
    scene = load_scene("paper_default")
    res = {"closure": compute(scene, "closure"), "grid": compute(scene, "grid", preset="draft"),
           "dsmc": compute(scene, "dsmc", particles=1000, time=5.0, seed=1)}
    out = {}
    for m, ds in res.items():
        write_dataset(ds, tmp / f"{m}.nc")
        out[m] = tmp / f"{m}.nc"
    write_dataset(stack_methods(res), tmp / "compare.nc")
    out["compare"] = tmp / "compare.nc"
    sw = sweep_from_dict({"scene": "paper_fig2", "methods": ["closure"],
                          "axes": [{"path": "mass_ratio", "values": [0.1, 0.3, 0.5]},
                                   {"path": "collisions.restitution", "start": 0.1,
                                    "stop": 1.0, "num": 10}]})
    run_sweep(sw, tmp / "sweep.nc", engine=SerialEngine(1), progress=False)
    out["sweep"] = tmp / "sweep.nc"
    return out


def _check(paths, kinds):
    names = [p.name for p in paths]
    for k in kinds:
        assert any(n.endswith(f"_{k}.png") for n in names), (k, names)
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == PNG and len(data) > 10_000


@pytest.mark.parametrize("kind,expect", [("grid", ["pdf", "speed", "tail"]),
                                         ("dsmc", ["pdf", "speed", "tail"]),
                                         ("compare", ["pdf", "speed", "tail"]),
                                         ("closure", ["temperature"]),
                                         ("sweep", ["temperature_ratio", "a2"])])
def test_every_output_kind(files, tmp_path, kind, expect):
    _check(plot_file(files[kind], tmp_path / "fig"), expect)


def test_default_location_and_cli(files, tmp_path, capsys):
    assert main(["plot", str(files["sweep"]), "-o", str(tmp_path) + "/"]) == 0
    text = capsys.readouterr().out
    assert "sweep_temperature_ratio.png" in text
    assert (tmp_path / "sweep_temperature_ratio.png").is_file()
    assert main(["plot", str(files["sweep"]), "-o", str(tmp_path / "x.png"), "--var",
                 "temperature", "--x", "mass_ratio", "--hue", "restitution"]) == 0
    assert (tmp_path / "x_temperature.png").is_file()
    assert main(["plot", str(tmp_path / "missing.nc")]) == 2
    assert main(["plot", str(files["sweep"]), "--var", "nonsense"]) == 2


def test_labels_from_attrs(files):
    from kinetic.dataset import open_dataset
    ds = open_dataset(files["sweep"])
    assert label(ds["temperature_ratio"]) == "temperature ratio T_1 / T_2 [1]"
    assert "restitution" in label(ds["restitution"])


def test_local_exponent_of_maxwellian_and_stretched_exponential():
    c = np.linspace(0.05, 8, 400)
    _, b = local_exponent(c, np.exp(-c ** 2))
    np.testing.assert_allclose(b[20:-2], 2.0, atol=1e-3)
    _, b = local_exponent(c, np.exp(-c ** 1.5 - 0.0 * c))
    assert np.all(np.abs(b[100:-2] - 1.5) < 0.05)


def test_missing_matplotlib_is_a_clear_error(monkeypatch, files):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(RuntimeError, match="matplotlib"):
        plot_file(files["closure"])
