"""Grid solver against the DSMC cross-check on the same scenes (slow).

Two independent methods for the same Boltzmann equation: they must agree within 3 combined
standard errors (DSMC batch-means stderr and the grid solver's own error estimate) on T_i,
T_1/T_2 and a2_i, on the paper's default scene and on a very inelastic (alpha = 0.2), mass
ratio 10 scene.
"""
import numpy as np
import pytest

from dsmc_check.homogeneous import run as dsmc_run
from kinetic.scene import load_scene
from kinetic.methods.grid import solve

pytestmark = pytest.mark.physics


def _sigma(ds, name):
    for suffix in ("_stderr", "_error"):
        if name + suffix in ds:
            return np.asarray(ds[name + suffix].values, float)
    raise KeyError(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_default", "inelastic_alpha02_mass10"])
def test_grid_agrees_with_dsmc(name):
    scene = load_scene(name)
    grid = solve(scene, preset="standard")
    dsmc = dsmc_run(scene, seed=2026)
    assert int(grid.status) == 0 and int(dsmc.status) == 0
    for var in ("temperature", "temperature_ratio", "a2"):
        g = np.asarray(grid[var].values, float)
        d = np.asarray(dsmc[var].values, float)
        sig = np.sqrt(_sigma(grid, var) ** 2 + _sigma(dsmc, var) ** 2)
        z = np.abs(g - d) / sig
        print(name, var, g, d, sig, z)
        assert np.all(z < 3.0), (var, g, d, sig)
