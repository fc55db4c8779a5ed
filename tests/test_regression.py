"""The numbers of every built-in scene do not move when the code is reorganised.

``tests/regression/baseline.json`` holds the outputs recorded by ``tests/regression/record.py``
(closure; grid at ``quick`` and ``standard``; a short fixed-seed DSMC).  Each entry is
recomputed and compared to 1e-12 relative, or 1e-14 absolute for quantities that are
differences near zero (residuals, the cooling rate of an elastic mixture): B_1 is computed by
one function now, and the collision quadrature's normalisation changed in its last bit
(2.0 -> 1.9999999999999998 in 2-D), which moves such differences by about 1e-16.  The local
tail exponent d ln(phi)/d ln(c) is a numerical derivative of ln(phi) where phi is small; it
amplifies the same last-bit change to about 1e-11 relative, so it is compared to 1e-9.
The ``standard`` grid solves of all scenes are ``slow``; the default scene's is always run, so
its known value (T_1/T_2 = 0.48019...) is pinned by the fast tier.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from regression import record

HERE = Path(__file__).resolve().parent / "regression"

BASELINE = json.loads((HERE / "baseline.json").read_text())
RTOL = 1e-12
ATOL = 1e-14
#: variables computed by numerical differentiation of small differences
LOOSE = {"tail_exponent": 1e-9}


def _cases():
    for key in sorted(BASELINE):
        scene, method = key.split("/")
        slow = method == "grid_standard" and scene != "paper_default"
        yield pytest.param(scene, method, id=key,
                           marks=[pytest.mark.slow] if slow else [])


def _close(a, b, rtol=RTOL) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return a == b or abs(a - b) <= max(rtol * max(abs(a), abs(b)), ATOL)


@pytest.mark.parametrize("scene,method", list(_cases()))
def test_numbers_do_not_move(scene, method):
    want = BASELINE[f"{scene}/{method}"]
    if "error" in want:
        with pytest.raises(Exception) as info:
            record.compute(scene, method)
        assert type(info.value).__name__ == want["error"]
        return
    got = record.numbers(record.compute(scene, method))
    missing = sorted(set(want) - set(got))
    assert not missing, f"variables gone: {missing}"
    moved = {k: (w, g) for k in want for w, g in zip(want[k], got[k])
             if not _close(w, g, LOOSE.get(k, RTOL))}
    assert not moved, f"{len(moved)} variables moved, e.g. {dict(list(moved.items())[:3])}"
    for k in want:
        assert len(want[k]) == len(got[k]), f"{k}: shape changed"


def test_default_scene_known_value():
    """The default scene's temperature ratio at the standard preset (fine preset reference
    0.480193 +- 6e-6; the DSMC's N -> infinity fit agrees to 3e-5)."""
    ds = record.compute("paper_default", "grid_standard")
    assert math.isclose(float(ds["temperature_ratio"]), 0.48019, abs_tol=5e-5)
