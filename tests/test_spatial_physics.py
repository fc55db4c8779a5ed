"""Spatial DSMC physics checks that take minutes (all ``slow``).

* Elastic collisions with the bath: T_i = T_b, a2 = 0, a uniform density (S(k) = 1) and
  d_2 = d, each within a few standard errors (docs/spatial.md, exact checks).
* A small, strongly bathed box with the hard_sphere rule reproduces the homogeneous DSMC and the
  grid solver on the same parameters (T_1/T_2 and a2 within 3 combined standard errors; T_i and
  T_1/T_2 within 0.3 % of it at alpha = 0.9 with about 35 particles per cell).
* Same seed, same output, whatever the thread count (subprocesses with 1 and 2 numba threads).
"""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from kinetic.scene import Scene

pytestmark = pytest.mark.slow


def _box(alpha, rate, box=10.0, numbers=(50, 50), masses=(0.5, 5.0)):
    return Scene.from_dict({
        "name": "box", "system": {"dimension": 2}, "space": {"box": [box, box]},
        "species": [{"name": "light", "mass": masses[0], "diameter": 1.0, "number": numbers[0]},
                    {"name": "heavy", "mass": masses[1], "diameter": 1.0, "number": numbers[1]}],
        "collisions": {"restitution": alpha},
        "bath": {"recipe": 2, "rate": rate, "temperature": 1.0}})


def _homogeneous_twin(sc):
    """The homogeneous scene with the spatial scene's kinetic densities."""
    d = sc.to_dict()
    d.pop("space")
    for sp, n in zip(d["species"], sc.densities):
        sp.pop("number", None)
        sp["density"] = float(n)
    d["name"] = sc.name + "_homogeneous"
    return Scene.from_dict(d)


def test_elastic_bath_gives_equilibrium_uniform_density_and_d2_equal_d():
    from dsmc_check.spatial import run

    sc = _box(1.0, 1.0)
    ds = run(sc, particles=8000, time=150 * sc.mean_free_time(), seed=11)
    t, te = ds.temperature.values, ds.temperature_stderr.values
    assert np.all(np.abs(t - 1.0) < 4 * te + 2e-3), (t, te)
    a2, a2e = ds.a2.values, ds.a2_stderr.values
    assert np.all(np.abs(a2) < 4 * a2e + 2e-3), (a2, a2e)
    d2, d2e = float(ds.correlation_dimension), float(ds.correlation_dimension_stderr)
    assert abs(d2 - 2.0) < 4 * d2e + 5e-3, (d2, d2e)
    sk = ds.structure_factor.values
    assert np.all(np.abs(np.nanmean(sk, axis=1) - 1.0) < 0.15), sk
    assert float(ds.temperature_ratio) == pytest.approx(1.0, abs=4 * float(
        ds.temperature_ratio_stderr) + 2e-3)


def test_small_box_strong_bath_matches_homogeneous_dsmc_and_grid():
    from dsmc_check.homogeneous import run as hrun
    from dsmc_check.spatial import run
    from kinetic.methods.grid import solve

    sc = _box(0.8, 1.0)
    tau = sc.mean_free_time()
    sp = run(sc, particles=8000, time=300 * tau, seed=3)
    hom = _homogeneous_twin(sc)
    h = hrun(hom, particles=20_000, time=1000 * tau, seed=4)
    g = solve(hom, preset="draft")
    for name in ("temperature_ratio", "a2"):
        a, ae = np.asarray(sp[name]), np.asarray(sp[name + "_stderr"])
        b, be = np.asarray(h[name]), np.asarray(h[name + "_stderr"])
        assert np.all(np.abs(a - b) < 3 * np.hypot(ae, be)), (name, a, ae, b, be)
        c = np.asarray(g[name])
        assert np.all(np.abs(a - c) < 3 * ae + 2e-3), (name, a, ae, c)


def test_strong_bath_weakly_inelastic_box_within_three_per_mille_of_homogeneous_dsmc():
    """alpha = 0.9, tau_b = 1, about 35 simulated particles per cell (the ppc dependence is in
    tests/benchmarks/spatial_resolution.py): T_i and T_1/T_2 within 0.3 % of the homogeneous
    DSMC up to twice the comparison's statistical error (about 0.15 %; measured +0.32 % for
    T_1/T_2 once, -0.10 to -0.17 % in tests/benchmarks/spatial_time_step.py)."""
    from dsmc_check.homogeneous import run as hrun
    from dsmc_check.spatial import run

    sc = Scene.from_dict(dict(_box(0.9, 1.0).to_dict(), dsmc={"cell_size": 0.66}))
    tau = sc.mean_free_time()
    sp = run(sc, particles=8000, time=600 * tau, seed=5)
    h = hrun(_homogeneous_twin(_box(0.9, 1.0)), particles=20_000, time=1000 * tau, seed=6)
    for name in ("temperature", "temperature_ratio"):
        a, b = np.asarray(sp[name]), np.asarray(h[name])
        rel = a / b - 1
        rel_err = np.hypot(np.asarray(sp[name + "_stderr"]) / a,
                           np.asarray(h[name + "_stderr"]) / b)
        # within 0.3 % up to twice the statistical error of the comparison (~0.15 %)
        assert np.all(np.abs(rel) < 3e-3 + 2 * rel_err), (name, rel, rel_err)


_REPRO = """
import sys, numpy as np
from kinetic.scene import Scene
from dsmc_check.spatial.driver import resolve, build_engine
sc = Scene.from_dict({"name": "b", "system": {"dimension": 2}, "space": {"box": [8.0, 8.0]},
    "species": [{"name": "a", "mass": 0.5, "diameter": 1.0, "number": 40},
                {"name": "b", "mass": 5.0, "diameter": 1.0, "number": 40}],
    "collisions": {"restitution": 0.5}, "bath": {"recipe": 2, "rate": 0.5}})
s = resolve(sc, particles=4000, time=1.0, seed=9)
e = build_engine(sc, s, np.ones(2))
e.threads = int(sys.argv[1])
e.advance(20, np.arange(1, 42, dtype=np.uint64) * 7919)
o = np.argsort(e.pid)
np.save(sys.argv[2], np.concatenate([e.x[o].ravel(), e.v[o].ravel()]))
"""


def test_same_seed_same_state_for_one_and_two_threads(tmp_path):
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    out = []
    for th in (1, 2):
        f = tmp_path / f"s{th}.npy"
        subprocess.run([sys.executable, "-c", _REPRO, str(th), str(f)], check=True, env=env,
                       timeout=900)
        out.append(np.load(f))
    assert np.array_equal(out[0], out[1])
