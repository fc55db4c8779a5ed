"""Anderson-accelerated preconditioned Richardson of the Cartesian steady solver
(kinetic.solvers.anderson) and its stop on the observables (kinetic.anisotropic_defect._small),
on small grids (16 x 16 per species, the quick quadrature)."""
import numpy as np
import pytest

from kinetic import anisotropic as an
from kinetic import anisotropic_build as ab
from kinetic.anisotropic_defect import _small
from kinetic.scene import load_scene
from kinetic.solvers.anderson import anderson_richardson, preconditioned_richardson
from kinetic.solvers.cartesian_two_level import TwoLevelProblem
from kinetic.solvers.newton_krylov import _log_step, newton_krylov


@pytest.fixture(scope="module")
def bath():
    """The bath [1.5, 0.5] on 16 x 16 grids (c_max 5, the sizing solve's), two-level
    preconditioner on 12 x 12: a problem factory and a start near the solution (Newton-Krylov
    to a max residual of 1e-2)."""
    scene = load_scene("paper_default").with_fields({"bath.temperature": [1.5, 0.5]})
    drv = an.driving(scene)
    theta, drift = an.start_state(scene, drv)
    res = an.PRESETS["quick"].resolution
    grids, op, fps = ab.build(scene, drv, theta, drift, 16, 5.0, res)
    coarse = ab.build(scene, drv, theta, drift, 12, 5.0, res)

    def make():
        return TwoLevelProblem(scene, grids, op, fps, coarse=coarse)
    r = newton_krylov(make(), ab.maxwellian_start(scene, theta, drift)(grids), tol=1e-2)
    assert r.converged
    return scene, make, r.u


def test_depth_zero_is_the_plain_iteration(bath):
    """Depth 0 is x <- x + step(-M^-1 R(x)) with M formed once at the start, written out here."""
    scene, make, u0 = bath
    ours = anderson_richardson(make(), u0, tol=1e-8, max_iter=3, depth=0)
    pb = make()
    c0 = pb.op.calls
    x = np.concatenate([u.ravel() for u in u0])
    R, aux = pb.residual(x)
    M = pb.preconditioner(x, aux)
    for _ in range(3):
        trial = x + _log_step(np.minimum(-M.matvec(R), 5.0))
        Rt, _ = pb.residual(trial)
        if np.abs(Rt).max() >= np.abs(R).max():
            break
        x, R = trial, Rt
    assert ours.operator_calls == pb.op.calls - c0
    for a, b in zip(ours.u, pb.split(x)):
        assert np.array_equal(a, b)
    assert np.array_equal(ours.last_residual, R)


def test_anderson_converges_and_its_residual_is_the_true_one(bath):
    scene, make, u0 = bath
    pb = make()
    r = anderson_richardson(pb, u0, tol=1e-6, max_iter=30, depth=3)
    assert r.converged and r.residual < 1e-6
    # one operator call per iteration plus the start
    assert r.operator_calls == r.newton_steps + 1
    x = np.concatenate([u.ravel() for u in r.u])
    R = make().residual(x)[0]
    assert np.array_equal(R, r.last_residual)
    assert np.abs(R).max() == r.residual
    plain = preconditioned_richardson(make(), u0, tol=1e-6, max_iter=30)
    assert r.newton_steps <= plain.newton_steps


def test_stop_on_the_observables(bath):
    scene, make, u0 = bath
    pb = make()
    small = _small(ab, scene, pb.grids, 1e-4)
    r = anderson_richardson(pb, u0, tol=1e-12, max_iter=30, depth=3, small=small)
    assert r.newton_steps < 5
    assert r.converged and r.residual > 1e-12 and "observables" in r.message
    # the next correction moves the temperatures by less than the tolerance, and the state is
    # within a few times that of the converged one
    x = np.concatenate([u.ravel() for u in r.u])
    assert small(x, -pb.preconditioner(None, None).matvec(r.last_residual))
    ref = anderson_richardson(make(), u0, tol=1e-9, max_iter=60, depth=3)
    assert ref.converged
    for g, a, b, m in zip(pb.grids, r.u, ref.u, scene.masses):
        Ta, Tb = g.moments(a, m)["temperature_axis"], g.moments(b, m)["temperature_axis"]
        assert np.max(np.abs(np.asarray(Ta) / np.asarray(Tb) - 1)) < 1e-3
    assert _small(ab, scene, pb.grids, 0.0) is None
    # a uniform shift of ln f moves no normalised moment; a narrowing moves the temperatures
    assert _small(ab, scene, pb.grids, 1e-4)(x, np.full_like(x, 0.1))
    narrow = np.concatenate([-0.01 * ((g.mesh[0] - g.centre[0]) / g.thermal_speed[0]).ravel() ** 2
                             for g in pb.grids])
    assert not _small(ab, scene, pb.grids, 1e-4)(x, narrow)
