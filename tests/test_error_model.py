"""The grid solver's error bars (kinetic.methods.grid_budget; docs/numerics.md#error-model).

Fast: on small scenes the ``quick`` and ``draft`` bars cover the difference to a ``standard``
solve (whose own error is far below those bars); the ``quick`` preset's error variables say that
the quadrature part is not estimated and how it is replaced; the identity-residual floor and the
status follow the residuals; the error model changes no value.  Slow: the same coverage on a 3-D
mixture and three species, against ``fine``.  The calibration itself (coverage per preset on a
suite of scenes against a refined reference) is ``tests/benchmarks/error_calibration.py``.
"""
import json

import numpy as np
import pytest

from kinetic.grid.presets import PRESETS
from kinetic.methods.grid import solve
from kinetic.methods.grid_budget import NOT_ESTIMATED, combine
from kinetic.scene import load_scene

QUANTITIES = ("temperature", "temperature_ratio", "a2", "a3")
_CACHE = {}


def _solve(name, preset, **kw):
    key = (name, preset, tuple(sorted(kw.items())))
    if key not in _CACHE:
        _CACHE[key] = solve(load_scene(name), preset=preset, **kw)
    return _CACHE[key]


def _misses(ds, ref):
    out = []
    for k in QUANTITIES:
        if k not in ds:
            continue
        true = np.abs(np.atleast_1d(ds[k].values) - np.atleast_1d(ref[k].values))
        bar = np.atleast_1d(ds[k + "_error"].values)
        out += [(k, i, float(t), float(b)) for i, (t, b) in enumerate(zip(true, bar)) if t > b]
    return out


@pytest.mark.parametrize("preset", ["quick", "draft"])
@pytest.mark.parametrize("name", ["paper_default", "one_species_white_noise"])
def test_bars_cover_the_difference_to_standard(name, preset):
    """|X(preset) - X(standard)| <= X_error(preset) for T_i, T_1/T_2, a2, a3 (on paper_default
    the earlier model's quick bar of T_1/T_2, 2.3e-4, did not cover its error of 2.8e-4)."""
    ds, ref = _solve(name, preset), _solve(name, "standard")
    assert int(ds.status) == 0, ds.attrs["message"]
    assert not _misses(ds, ref)


def test_bars_are_not_absurdly_large():
    """Covering bars, but not absurdly large ones: on the default scene the median of bar /
    |draft - standard| over the quantities is below 100 (the calibration suite's median is ~25
    at draft, tests/benchmarks/error_calibration.py)."""
    ds, ref = _solve("paper_default", "draft"), _solve("paper_default", "standard")
    ratios = []
    for k in QUANTITIES:
        true = np.abs(np.atleast_1d(ds[k].values) - np.atleast_1d(ref[k].values))
        bar = np.atleast_1d(ds[k + "_error"].values)
        ratios += list(bar / np.maximum(true, 1e-12))
    assert np.median(ratios) < 100.0


def test_quick_error_variables_say_what_they_include():
    quick, draft = _solve("paper_default", "quick"), _solve("paper_default", "draft")
    for k in QUANTITIES:
        v = quick[k + "_error"]
        assert v.attrs["quadrature_error"].startswith("not estimated"), v.attrs
        assert "NOT estimated" in v.attrs["comment"]
        assert "estimated" == draft[k + "_error"].attrs["quadrature_error"]
        assert "NOT" not in draft[k + "_error"].attrs["comment"]
    budget = json.loads(quick.attrs["error_budget"])
    assert budget["a2"]["quadrature"] == NOT_ESTIMATED
    assert budget["a2"]["unchecked_quadrature"] == PRESETS["quick"].unchecked_quadrature > 0
    assert isinstance(json.loads(draft.attrs["error_budget"])["a2"]["quadrature"], list)


def test_error_model_changes_no_value():
    """The quadrature check only adds to the bars: the values are the same with and without."""
    a = _solve("paper_default", "quick")
    b = _solve("paper_default", "quick", quadrature_check=True)
    for k in QUANTITIES:
        np.testing.assert_array_equal(a[k].values, b[k].values)
    # with the check the quadrature part is measured, so the bars differ
    assert not np.array_equal(a["a2_error"].values, b["a2_error"].values)


def test_combine_residual_floor_and_single_grid():
    p = PRESETS["standard"]
    best = {"temperature": np.array([2.0, 1.0]), "temperature_ratio": np.array(2.0),
            "a2": np.array([0.1, -0.05]), "a3": np.array([0.0, 0.0])}
    zero = {k: np.zeros_like(v) for k, v in best.items()}
    e_res, f4_res = np.array([1e-3, -2e-3]), np.array([-4e-3, 0.0])
    err, parts = combine(p, best, zero, zero, e_res, f4_res)
    w = p.residual_weight
    np.testing.assert_allclose(err["temperature"], w * np.array([2e-3, 2e-3]))
    np.testing.assert_allclose(err["temperature_ratio"], w * 2.0 * np.hypot(1e-3, 2e-3))
    np.testing.assert_allclose(err["a2"], [w * 1.1 * 4e-3, 10 * p.tol])
    assert parts["a2"]["residual"][0] == pytest.approx(w * 1.1 * 4e-3)
    # the discretisation part wins when it is larger
    big = {k: np.full_like(np.asarray(v, float), 1.0) for k, v in best.items()}
    err, _ = combine(p, best, big, big, e_res, f4_res)
    np.testing.assert_allclose(err["a3"], np.hypot(p.grid_safety / 15.0, p.quadrature_safety))
    # one grid only: no estimate of the discretisation error, no bar
    nan = {k: np.full_like(np.asarray(v, float), np.nan) for k, v in best.items()}
    err, _ = combine(p, best, nan, zero, e_res, f4_res)
    assert np.all(np.isnan(err["a2"]))


def test_status_reflects_the_identity_residual():
    """Status 1 with a message when the identity residual exceeds what the preset allows; the
    limits tighten with the preset's accuracy (at standard, 2.2e-3 is no longer accepted)."""
    ok = _solve("paper_default", "quick")
    worst = float(np.max(np.abs(np.concatenate([ok.energy_residual.values,
                                                ok.fourth_moment_residual.values]))))
    assert int(ok.status) == 0 and worst < PRESETS["quick"].residual_limit
    ds = _solve("paper_default", "quick", residual_limit=worst / 2)
    assert int(ds.status) == 1
    assert "moment identities" in ds.attrs["message"] and "'draft'" in ds.attrs["message"]
    limits = [PRESETS[n].residual_limit for n in ("quick", "draft", "standard", "fine")]
    assert limits == sorted(limits, reverse=True) and PRESETS["standard"].residual_limit < 2.2e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", ["spheres_3d", "three_species"])
@pytest.mark.parametrize("preset", ["quick", "draft", "standard"])
def test_bars_cover_the_difference_to_fine(name, preset):
    ds, ref = _solve(name, preset), _solve(name, "fine")
    assert not _misses(ds, ref)
