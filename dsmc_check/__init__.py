"""dsmc_check: continuous-time homogeneous DSMC that cross-checks the kinetic grid solver.

Front door: :func:`dsmc_check.homogeneous.run` (also ``dsmc-check run`` and
``python -m dsmc_check run``).  Physics: docs/physics.md#collision-rule and docs/physics.md#heat-bath and docs/physics.md#observables and docs/physics.md#cooling-state and docs/physics.md#anisotropy.
Importing the package is cheap: ``run`` (numba kernels) is imported on first use.
"""
__all__ = ["run"]


def __getattr__(name):
    if name == "run":
        from .homogeneous import run
        return run
    raise AttributeError(f"module 'dsmc_check' has no attribute {name!r}")
