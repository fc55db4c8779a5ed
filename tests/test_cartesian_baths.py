"""The local bound on the Cartesian extrapolation beyond the grid (kernels.cartesian, issue 16)
and the mild anisotropic baths it lets converge. docs/numerics.md, the Cartesian bath paragraph.

Before the bound the extrapolated ln f was capped only one e-fold above the *highest* value on
the boundary ring, some 20 e-folds above a corner; the corner's gain then exploded in Newton's
trial steps and the sizing solve of the bath [1.3, 0.7] never converged.
"""
import numpy as np
import pytest

from kinetic import anisotropic as an
from kinetic import anisotropic_build as ab
from kinetic.grid.cartesian import CartesianGrid
from kinetic.kernels.cartesian import LOCAL_MARGIN
from kinetic.operators.cartesian_collision import CartesianResolution
from kinetic.operators.cartesian_jacobian import _pair_derivatives
from kinetic.scene import load_scene


def _rising_x():
    """A grid and an ln f that decays along y but rises along x (its quadratic extrapolation
    beyond the x edges grows)."""
    g = CartesianGrid(12, (0.2, -0.1), (1.0, 1.3), 5.0)
    X, Y = g.mesh
    return g, 0.05 * (X - 0.2) ** 2 - 0.5 * ((Y + 0.1) / 1.3) ** 2


def test_extrapolation_stays_within_one_e_fold_of_its_nearest_boundary_point():
    g, u = _rising_x()
    x, y = g.axes
    # beyond the corner (x_max, y_max): the corner node's value + 1
    far = g.log_f(u, np.array([x[-1] + 20.0, x[-1] + 30.0]), np.array([y[-1] + 0.5, y[-1] + 1.0]))
    assert np.allclose(far, u[-1, -1] + LOCAL_MARGIN, atol=1e-12)
    # beyond the x edge at a y between nodes: the boundary line's cubic (exact for this
    # quadratic) + 1
    yq = np.array([0.5 * (y[9] + y[10]), y[2] + 0.3 * (y[3] - y[2])])
    got = g.log_f(u, np.full(2, x[-1] + 20.0), yq)
    edge = 0.05 * (x[-1] - 0.2) ** 2 - 0.5 * ((yq + 0.1) / 1.3) ** 2
    assert np.allclose(got, edge + LOCAL_MARGIN, atol=1e-12)
    # the grid's scalar cap lies 10-20 e-folds higher at these points: it does not bind there
    assert CartesianGrid.cap(u) - far.max() > 10.0
    # the scalar argument still applies where it is lower (the relaxation's low cap)
    low = float(min(u[0].min(), u[-1].min(), u[:, 0].min(), u[:, -1].min())) + 1.0
    out = np.empty(1)
    from kinetic.kernels.cartesian import interp_log2
    interp_log2(u, *g.geometry, low, np.array([x[-1] + 20.0]), np.array([yq[0]]), out)
    assert out[0] == pytest.approx(low, abs=1e-12) and low < got[0]


def test_maxwellians_stay_exact_just_beyond_the_edges_and_corners():
    """Drifting anisotropic Maxwellian whose centre is off the grid's: just outside an edge
    next to a corner the point lies within half a cell of a node where ln f is several e-folds
    lower; the bound is taken at the nearest point of the grid, so it does not bind."""
    g = CartesianGrid(12, (0.3, -0.2), (1.0, 1.4), 6.5)
    T, drift = (0.8, 1.5), (0.45, -0.35)
    u = g.maxwellian_log(0.7, 1.0, T, drift)
    x, y = g.axes
    rng = np.random.default_rng(3)
    xs = np.concatenate([x[-1] + rng.uniform(0, 0.2, 200), rng.uniform(x[0], x[-1], 200),
                         x[0] - rng.uniform(0, 3.0, 200)])
    ys = np.concatenate([rng.uniform(y[0], y[-1], 200), y[0] - rng.uniform(0, 0.2, 200),
                         y[-1] + rng.uniform(0, 3.0, 200)])
    exact = (np.log(0.7) - 0.5 * np.log(2 * np.pi * T[0]) - 0.5 * np.log(2 * np.pi * T[1])
             - (xs - drift[0]) ** 2 / (2 * T[0]) - (ys - drift[1]) ** 2 / (2 * T[1]))
    assert np.max(np.abs(g.log_f(u, xs, ys) - exact) / (1 + np.abs(exact))) < 1e-11


def test_gain_jacobian_includes_the_bound():
    """Where the bound holds the extrapolation, the gain depends on the boundary nodes through
    it: the kernel's Jacobian (``gain_loss_jacobian_pair``) against central differences of the
    gain and loss frequency at a state whose extrapolation beyond the x edges rises."""
    sc = load_scene("paper_default")
    drv = an.driving(sc)
    theta = np.array([[0.15, 0.13], [0.3, 0.28]])
    grids, op, _ = ab.build(sc, drv, theta, np.zeros((2, 2)), 8, 5.0,
                            CartesianResolution(2, 1.5, 5.0, 6, 2))
    rng = np.random.default_rng(2)
    u = []
    for i, g in enumerate(grids):
        X, Y = g.mesh
        xi, eta = X / g.thermal_speed[0], Y / g.thermal_speed[1]
        u.append(0.05 * xi ** 2 - eta ** 2 + 0.01 * rng.standard_normal(X.shape))
    p = op.pairs[1]                                       # (0, 1): both grids' extrapolation
    JGi, JGj, JNj, G, nu = _pair_derivatives(op, u, p)
    errs = []
    for k, J in ((p.i, JGi), (p.j, JGj)):
        D = np.zeros_like(J)
        for c in range(u[k].size):
            up, um = [a.copy() for a in u], [a.copy() for a in u]
            up[k].flat[c] += 1e-6
            um[k].flat[c] -= 1e-6
            D[:, c] = (op.raw_pair(up, p)[0] - op.raw_pair(um, p)[0]).ravel() / 2e-6
        # the scalar cap (one e-fold above the ring's largest value) binds next to the ring's
        # largest node, whose column the Jacobian leaves out (a constant cap): skip it
        ring = np.zeros(u[k].shape, bool)
        ring[0], ring[-1], ring[:, 0], ring[:, -1] = True, True, True, True
        top = np.argmax(np.where(ring, u[k], -np.inf))
        keep = np.arange(u[k].size) != top
        errs.append(np.linalg.norm((J - D)[:, keep]) / np.linalg.norm(D[:, keep]))
    for g, a in zip(grids, u):                            # the bound holds beyond the x edges
        x, y = g.axes
        out = g.log_f(a, np.array([x[-1] + 2 * g.h[0]]), np.array([y[4]]))
        assert out[0] == pytest.approx(a[-1, 4] + LOCAL_MARGIN, abs=1e-12)
    assert max(errs) < 1e-4, errs


def test_sizing_solve_of_the_bath_13_07_converges():
    """The draft preset's sizing solve (16^2, c_max 5, the quick quadrature) of the bath
    [1.3, 0.7] from the Maxwellian start: 22 calls with the local bound; with the scalar cap
    alone it stalled (max residual 2.8 after 21 pseudo-transient steps, 26 Newton steps)."""
    sc = load_scene("paper_default").with_fields({"bath.temperature": [1.3, 0.7]})
    drv = an.driving(sc)
    p = an.PRESETS["draft"]
    theta, drift = an.start_state(sc, drv)
    s = ab.solve_on(sc, drv, theta, drift, p.sizing_points, p.sizing_c_max,
                    an.PRESETS["quick"].resolution, ab.maxwellian_start(sc, theta, drift),
                    p.sizing_tol, max_ptc=an.NARROW_PTC)
    assert s.result.converged, s.result.message
    T = np.array([m["temperature_axis"] for m in s.moments])
    assert np.all(T[:, 0] > T[:, 1])                      # the bath's anisotropy


BATH_13_07 = {"temperature_axis": (0.1521897, 0.1229993, 0.3316563, 0.2410805),
              "a2": (0.0320982, 0.0397645)}
"""Cartesian reference of the bath [1.3, 0.7] (``tests/benchmarks/cartesian_bath_reference.py
--bath 1.3,0.7``: 64^2 and 96^2 extrapolated, grid part <= 5.2e-6 relative in T_i,k, plus the
refined quadrature's change on 64^2, -1.4e-5 to -3.0e-5 in T_i,k; 156 s CPU)."""


@pytest.mark.slow
def test_draft_bath_13_07_against_its_reference():
    """``kinetic run paper_default --set 'bath.temperature=[1.3,0.7]'`` (the draft preset):
    converged (before the local bound: status 1 after 283 s CPU), T_i,k within 1e-4 relative of
    the reference and within their bars (measured 5e-7 to 4.7e-5 against bars of 1.4e-3),
    a2 within its bar; about 10 s CPU."""
    sc = load_scene("paper_default").with_fields({"bath.temperature": [1.3, 0.7]})
    ds = an.solve(sc, "draft")
    assert int(ds["status"]) == 0, ds.attrs["message"]
    for k, tol in (("temperature_axis", 1e-4), ("a2", None)):
        x, e = ds[k].values.ravel(), ds[k + "_error"].values.ravel()
        ref = np.array(BATH_13_07[k])
        assert np.all(np.abs(x - ref) < e), (k, x - ref, e)
        if tol is not None:
            assert np.all(np.abs(x - ref) < tol * ref), (k, (x - ref) / ref)
