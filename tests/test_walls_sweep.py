"""The omega sweep of the harmonic wall (kinetic/scenes/paper_wall_omega_sweep.toml): the sweep
over the bottom-wall table carries the frequency as its coordinate and the density-maximum height
(with its batch-means error) per omega; profiles.density_peak_batches on known profiles."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dsmc_check.spatial import profiles as P
from kinetic.engines import SerialEngine
from kinetic.sweep import load_sweep, point_seed, run_sweep, sweep_from_dict
from kinetic.sweep.assemble import _coord_values


def _wall(om):
    return {"kind": "harmonic", "amplitude": 1.0, "frequency": om, "restitution": 0.9}


def test_builtin_omega_sweep_axis():
    """The built-in sweep sets the wall's own key (space.bottom_wall.frequency); an axis over
    whole wall tables takes the one key that changes as its coordinate."""
    sw = load_sweep("paper_wall_omega_sweep")
    assert sw.methods == ("dsmc",) and sw.axes[0].name == "omega"
    np.testing.assert_array_equal(_coord_values(sw.axes[0]), [2.0, 3.0, 4.0, 5.0, 6.0])
    for i, om in enumerate(_coord_values(sw.axes[0])):
        w = sw.point_scene(i).space.bottom_wall
        assert (w.kind, w.amplitude, w.frequency, w.restitution) == ("harmonic", 1.0, om, 0.9)
    tables = sweep_from_dict({"scene": "paper_wall_harmonic_w2", "methods": ["dsmc"], "axes": [
        {"path": "space.bottom_wall", "values": [_wall(2.0), _wall(5.0)]}]})
    np.testing.assert_array_equal(_coord_values(tables.axes[0]), [2.0, 5.0])
    assert tables.point_scene(1).space.bottom_wall.frequency == 5.0
    # tables differing in more than one key: the coordinate is the tables as text
    two = sweep_from_dict({"scene": "paper_wall_harmonic_w2", "methods": ["dsmc"], "axes": [
        {"path": "space.bottom_wall", "values": [_wall(2.0), {**_wall(3.0), "amplitude": 0.5}]}]})
    assert _coord_values(two.axes[0])[1].startswith('{"amplitude": 0.5')


def test_tiny_omega_sweep_gives_density_max_height(tmp_path):
    """Two omegas, 200 particles, a short run: the output has density_max_height(omega, species)
    and its error, and each point equals the walled driver's own result at the point's seed."""
    from kinetic.methods.dsmc_run import run

    sw = sweep_from_dict({
        "name": "tiny_omega", "scene": "paper_wall_harmonic_w2", "methods": ["dsmc"],
        "seed": 7, "set": {"dsmc.burn_in": 1.0, "dsmc.time_step": 0.02},
        "dsmc": {"particles": 200, "time": 4.0},
        "axes": [{"path": "space.bottom_wall", "name": "omega",
                  "values": [_wall(2.0), _wall(4.0)]}]})
    ds, summ = run_sweep(sw, tmp_path / "o.nc", engine=SerialEngine(1), progress=False)
    assert summ.failed == 0
    assert list(ds["omega"].values) == [2.0, 4.0]
    h = ds["density_max_height"]
    assert h.dims == ("omega", "species")
    assert np.all(np.isfinite(h.values)) and np.all(ds["density_max_height_err"].values > 0)
    one = run(sw.point_scene(1), particles=200, time=4.0, seed=point_seed(7, 1), progress=False)
    np.testing.assert_array_equal(h.values[1], one["density_max_height"].values)
    # `kinetic plot` of such a sweep draws the density-maximum height against omega
    pytest.importorskip("matplotlib")
    from kinetic.plot import plot_dataset
    paths = plot_dataset(ds, tmp_path / "om")
    assert [Path(p).name for p in paths] == ["om_density_max_height.png"]


def test_density_peak_batches():
    rng = np.random.default_rng(2)
    y = np.linspace(0.05, 9.95, 100)
    peaked = 1000 * np.exp(-0.5 * ((y - 3.3) / 0.8) ** 2)
    batches = rng.poisson(np.broadcast_to(peaked, (16, y.size))).astype(float)
    peak, err = P.density_peak_batches(y, batches)
    assert peak == pytest.approx(3.3, abs=0.05) and 0 < err < 0.05
    # a flat profile has no well-defined maximum: the error says so
    flat = rng.poisson(100.0, (16, y.size)).astype(float)
    _, err_flat = P.density_peak_batches(y, flat)
    assert err_flat > 0.5
    assert np.isnan(P.density_peak_batches(y, batches[:1])[1])


def test_wall_key_paths_are_checked():
    from kinetic.errors import SceneError
    from kinetic.scene import load_scene

    sc = load_scene("paper_wall_harmonic_w2")
    assert sc.with_fields({"space.bottom_wall.frequency": 4.5}).space.bottom_wall.frequency == 4.5
    with pytest.raises(SceneError, match="space.bottom_wall.frequency"):
        sc.with_fields({"space.bottom_wall.frequency": -1.0})
    with pytest.raises(SceneError, match="unknown field path"):
        sc.with_fields({"space.side_wall.frequency": 1.0})
