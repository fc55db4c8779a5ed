"""The accurate quadrature on the central disc of a Cartesian grid
(kernels.cartesian.gain_loss_nodes, operators.cartesian_disc) on small grids (16 x 16 per species, the bath [1.5, 0.5])."""
import numpy as np
import pytest

from kinetic import anisotropic as an
from kinetic import anisotropic_build as ab
from kinetic.kernels.cartesian import gain_loss_nodes
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.operators.cartesian_defect import quadrature_defect
from kinetic.operators.cartesian_disc import disc_defect, disc_mask
from kinetic.scene import load_scene
from kinetic.solvers.newton_krylov import Problem

ACCURATE = CartesianResolution(4, 1.0, 5.0, 16, 5)


@pytest.fixture(scope="module")
def bath():
    scene = load_scene("paper_default").with_fields({"bath.temperature": [1.5, 0.5]})
    drv = an.driving(scene)
    theta, drift = an.start_state(scene, drv)
    # a drift on the heavy species, so that the partner's centre is off the own grid's centre
    drift = drift + np.array([[0.0, 0.0], [0.05, -0.02]])
    cheap = an.PRESETS["quick"].resolution
    grids, op, fps = ab.build(scene, drv, theta, drift, 16, 5.0, cheap)
    u = ab.maxwellian_start(scene, theta * np.array([[1.1, 0.9], [0.95, 1.05]]), drift)(grids)
    return scene, drv, theta, drift, Problem(scene, grids, op, fps), u


def test_node_kernel_is_the_pair_kernel_at_its_nodes(bath):
    scene, drv, theta, drift, pb, u = bath
    op = pb.op
    rng = np.random.default_rng(1)
    for p in op.pairs:
        G, nu, mom = op.raw_pair(u, p)
        nodes = np.argwhere(rng.random(G.shape) < 0.3)
        gi, gj = pb.grids[p.i], pb.grids[p.j]
        out = [np.zeros_like(G), np.zeros_like(nu), np.zeros_like(mom)]
        gain_loss_nodes(nodes, u[p.i], gi.geometry, gi.cap(u[p.i]), u[p.j], gj.geometry,
                        gj.cap(u[p.j]), p.centre, p.rmax, p.width, p.xg, p.wg, p.th[0],
                        p.th[1], p.th[2], p.im[0], p.im[1], p.im[2], p.ki, p.kj, p.coef, p.sig,
                        op.b1, *out)
        sel = np.zeros(G.shape, bool)
        sel[nodes[:, 0], nodes[:, 1]] = True
        for a, b in zip(out, (G, nu, mom)):
            assert np.allclose(a[sel], b[sel], rtol=1e-13, atol=0.0)
            assert np.all(a[~sel] == 0.0)


def test_disc_defect_is_the_full_defect_on_a_covering_disc_and_zero_on_none(bath):
    scene, drv, theta, drift, pb, u = bath
    pa = Problem(scene, *ab.build(scene, drv, theta, drift, 16, 5.0, ACCURATE))
    full = quadrature_defect(pa, pb, u)
    d, R_c, aux, masks = disc_defect(pb, ACCURATE, 1e3, u)
    assert all(m.all() for m in masks)
    x = np.concatenate([ui.ravel() for ui in u])
    assert np.allclose(R_c, pb.residual(x)[0], rtol=0.0, atol=1e-13)
    scale = max(np.abs(a).max() for a in full)
    assert scale > 1e-3          # the two quadratures differ
    for a, b in zip(d, full):
        assert np.allclose(a, b, rtol=0.0, atol=1e-12 * (1.0 + np.abs(b).max()))
    d0, _, _, masks0 = disc_defect(pb, ACCURATE, 0.0, u)
    assert not any(m.any() for m in masks0)
    assert max(np.abs(a).max() for a in d0) == 0.0


def test_disc_defect_changes_the_disc_and_little_else(bath):
    scene, drv, theta, drift, pb, u = bath
    pa = Problem(scene, *ab.build(scene, drv, theta, drift, 16, 5.0, ACCURATE))
    full = quadrature_defect(pa, pb, u)
    d, _, (nu, gain), masks = disc_defect(pb, ACCURATE, 2.0, u)
    for g, m, a, b, n, G, ui in zip(pb.grids, masks, d, full, nu, gain, u):
        assert m.any() and not m.all()
        assert np.array_equal(m, disc_mask(g, 2.0))
        # inside: the accurate terms (the corrections differ slightly: they see the whole grid)
        assert np.abs(a[m] - b[m]).max() < 0.2 * np.abs(b[m]).max()
        # outside: only the corrections' change of the gain, a small fraction of the gain
        rel = np.abs(a[~m]) / (G / (n * np.exp(ui)))[~m]
        assert 0.0 < rel.max() < 0.05


def test_defect_points_and_the_points_override():
    """``defect_points`` replaces points[0] in the defect pipeline only; a ``points`` override
    clears it; the first grid must be the coarser."""
    from dataclasses import replace

    from kinetic.anisotropic_defect import defect_pipeline

    p = an._preset("draft", {"points": (20, 40)})
    assert p.points == (20, 40) and p.defect_points == 0
    q = replace(an.PRESETS["draft"], points=(12, 16), defect_points=16)
    with pytest.raises(ValueError, match="coarser"):
        defect_pipeline(None, None, q, None, None, None, lambda s: None)
