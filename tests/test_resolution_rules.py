"""Quadrature rules per pair: ``Resolution.strong`` (a finer rule for pairs with a large kick
factor) and fine's own 3-D rule (kinetic/grid/presets.py)."""
import numpy as np
import pytest

from kinetic.grid.presets import PRESETS, refined, resolve_preset
from kinetic.grid.radial import RadialGrid
from kinetic.operators.collision import CollisionOperator, pair_extra_points
from kinetic.operators.resolution import Resolution, pair_kick
from kinetic.scene import load_scene

CHEAP = Resolution(3, 7.0, 8, 3, 4)
STRONG = Resolution(4, 7.0, 12, 5, 6)
RULE = Resolution(3, 7.0, 8, 3, 4, strong=STRONG, strong_kick=2.0)


def test_pair_kick_is_the_largest_restituting_factor():
    assert pair_kick(0.5, 1.0, 1.0) == pytest.approx(1.5)
    assert pair_kick(0.7, 1.0, 4.0) == pytest.approx((1 + 1 / 0.7) * 0.8)
    assert pair_kick(0.1, 5.0, 0.5) == pytest.approx(11 * 5.0 / 5.5)


def test_for_kick_switches_at_the_threshold():
    assert RULE.for_kick(1.9) is RULE
    assert RULE.for_kick(2.0) is RULE
    assert RULE.for_kick(2.01) is STRONG
    assert CHEAP.for_kick(100.0) is CHEAP


@pytest.mark.parametrize("alpha", [0.9, 0.2])
def test_operator_uses_the_strong_rule_only_for_strong_pairs(alpha):
    """Equal masses: kick 1.06 at alpha = 0.9 (cheap rule), 3.0 at 0.2 (strong rule); the
    relative-angle rule of every pair has the size of its rule plus the extra points."""
    scene = (load_scene("spheres_3d").with_field("collisions.restitution", alpha))
    grids = [RadialGrid(3, 10, float(np.sqrt(2 * 1.0 / m)), 8.0) for m in scene.masses]
    op = CollisionOperator(scene, grids, RULE)
    for p in op.pairs:
        kick = max(p.ki, p.kj)
        base = STRONG if kick > 2.0 else CHEAP
        assert p.angle.cos.size == base.angles + 4 * pair_extra_points(kick)
    assert any(max(p.ki, p.kj) > 2.0 for p in op.pairs) == (alpha == 0.2)


def test_fine_has_its_own_3d_rule_and_keeps_the_2d_rule_for_strong_pairs():
    fine = PRESETS["fine"]
    r3 = fine.for_dimension(3).resolution
    assert fine.for_dimension(2).resolution == fine.resolution
    assert r3.angles < fine.resolution.angles and r3.impact < fine.resolution.impact
    assert r3.for_kick(3.5) == fine.resolution
    # where extra points start (kick > 3), the strong rule; the 3-D built-in scenes' pairs
    # (spheres_3d: masses 0.5 and 5 at alpha = 0.5; the 3-D mixture) keep the cheap rule
    assert pair_extra_points(3.0) == 0 and pair_extra_points(3.01) == 1
    assert r3.for_kick(pair_kick(0.5, 0.5, 5.0)) is r3
    assert r3.for_kick(pair_kick(0.7, 1.0, 4.0)) is r3
    assert r3.for_kick(pair_kick(0.1, 0.5, 5.0)) == fine.resolution


def test_refined_rule_refines_the_strong_rule_too():
    r = refined(RULE)
    assert r.angles > RULE.angles and r.strong.angles > STRONG.angles
    assert r.strong_kick == RULE.strong_kick
    assert refined(CHEAP).strong is None


def test_explicit_quadrature_sizes_hold_for_every_pair_and_dimension():
    p = resolve_preset("fine", {"angles": 30})
    for d in (2, 3):
        r = p.for_dimension(d).resolution
        assert r.angles == 30 and r.strong is None
        assert r.for_kick(10.0).angles == 30
