"""Stability of the grid solver at the extremes of the parameter space.

Fast part (CI): a seeded pairwise covering array over the *extreme* levels of every factor of
``tests/benchmarks/extremes.py`` (restitution 0.05 and 1, mass ratio 1 and 1000, x_1 = 1e-3 and
0.999, diameter ratio 1 and 5, tau_b/tau_c = 0.1 and 1e4, d = 2 and 3, recipes 1, 2 and white
noise), on tiny grids (one grid of 12 points, draft quadrature). Every point must either pass all
checks of ``extremes.check_point`` (status ok, f > 0 and finite, mass residual < 1e-12, energy
residual below the bound, finite T_i, tails reached) or be refused with a clear message.
The whole matrix (all levels, pairwise + corners) is the script ``tests/benchmarks/extremes.py``.

Slow part (``-m slow``): a few extreme points against the DSMC.
"""
import math

import numpy as np
import pytest

from benchmarks import extremes as X

pytestmark = pytest.mark.physics

EXTREME_LEVELS = {f: ((v[0], v[-1]) if f != "recipe" else v) for f, v in X.FACTORS.items()}
CI_POINTS = X.covering_array(EXTREME_LEVELS, 2, seed=6)


def test_covering_array_covers_every_pair():
    full = X.covering_array(X.FACTORS, 2, seed=6)
    names = list(X.FACTORS)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            seen = {(p[names[a]], p[names[b]]) for p in full}
            for la in X.FACTORS[names[a]]:
                for lb in X.FACTORS[names[b]]:
                    assert (la, lb) in seen, (names[a], la, names[b], lb)
    # far smaller than the product, not far above the lower bound (6 x 6 levels)
    assert 36 <= len(full) <= 60 < math.prod(len(v) for v in X.FACTORS.values())


def _ci_param(p):
    # alpha = 0.05 with m2/m1 = 1000: minutes on 2 cores (the sizing Newton fails and the
    # pseudo-transient fallback takes many steps): slow part
    slow = p["alpha"] == 0.05 and p["mass_ratio"] == 1000.0
    return pytest.param(p, id=X.label(p), marks=[pytest.mark.slow] if slow else [])


OUTCOMES: dict = {}
#: fewest points of the fast covering design that must be solved (not refused); measured 5 of
#: 7: one white-noise elastic corner has no steady state (refused by design), one draft solve
#: has a moment-identity residual of 1.9e-2 above draft's limit 1e-2 (status 1, advising
#: 'standard')
SOLVED_FRACTION_FLOOR = 0.7


@pytest.mark.parametrize("point", [_ci_param(p) for p in CI_POINTS])
def test_extreme_point(point):
    r = X.check_point(point, "draft", **X.TINY)
    OUTCOMES[X.label(point)] = r["outcome"]
    assert r["outcome"] in ("ok", "refused"), r.get("reason")
    if r["outcome"] == "refused":
        # a refusal must say what was hit: a non-empty message with a field or a limit in it
        assert len(r["reason"]) > 20, r["reason"]
    else:
        assert np.isfinite(r["ratio"]) and r["mass_residual"] < X.MASS_BOUND


def test_most_extreme_points_are_solved():
    """A solver that stopped converging everywhere would pass every point as "refused": the
    fraction of solved points of the fast design has a floor."""
    fast = [p for p in CI_POINTS if not _ci_param(p).marks]
    if len(OUTCOMES) < len(fast):
        pytest.skip("needs the point tests of this module in the same run")
    solved = sum(OUTCOMES[X.label(p)] == "ok" for p in fast)
    assert solved >= SOLVED_FRACTION_FLOOR * len(fast), (solved, len(fast))


def test_white_noise_elastic_is_refused_clearly():
    p = dict(alpha=1.0, mass_ratio=10.0, x1=0.5, diameter_ratio=1.0, tau_ratio=10.0,
             dimension=2, recipe="white_noise")
    r = X.check_point(p, "draft", **X.TINY)
    assert r["outcome"] == "refused"
    assert "restitution" in r["reason"]


SLOW_POINTS = [
    dict(alpha=0.05, mass_ratio=10.0, x1=0.5, diameter_ratio=1.0, tau_ratio=10.0, dimension=2,
         recipe="2"),
    dict(alpha=0.2, mass_ratio=10.0, x1=0.5, diameter_ratio=5.0, tau_ratio=100.0, dimension=3,
         recipe="1"),
    dict(alpha=0.5, mass_ratio=1.0, x1=0.999, diameter_ratio=1.0, tau_ratio=1e3, dimension=2,
         recipe="white_noise"),
    dict(alpha=0.9, mass_ratio=10.0, x1=0.001, diameter_ratio=5.0, tau_ratio=0.1, dimension=2,
         recipe="2"),
]


@pytest.mark.slow
@pytest.mark.parametrize("point", SLOW_POINTS, ids=[X.label(p) for p in SLOW_POINTS])
def test_extreme_point_against_dsmc(point):
    from dsmc_check import homogeneous as H
    from kinetic.methods.grid import solve

    scene = X.make_scene(point)
    # the standard preset: draft leaves moment-identity residuals of ~1e-2 at some of these
    # points and says so (status 1, advising 'standard')
    g = solve(scene, preset="standard")
    assert int(g.status) == 0, g.attrs["message"]
    d = H.run(scene, particles=20_000, time=600 * scene.mean_free_time(), seed=3,
              progress=False)
    # finite-N bias of the DSMC is O(1/N_i): allow 5 standard errors plus 1e-3 relative
    for k in range(2):
        err = 5 * float(d.temperature_stderr[k]) + float(g.temperature_error[k]) \
            + 1e-3 * float(g.temperature[k])
        assert abs(float(d.temperature[k]) - float(g.temperature[k])) < err, (k, d.temperature.values,
                                                                            g.temperature.values)
        aerr = 5 * float(d.a2_stderr[k]) + float(g.a2_error[k]) + 2e-3
        assert abs(float(d.a2[k]) - float(g.a2[k])) < aerr, (k, d.a2.values, g.a2.values)
