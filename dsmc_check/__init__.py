"""dsmc_check: continuous-time homogeneous DSMC that cross-checks the kinetic grid solver.

Front door: :func:`dsmc_check.homogeneous.run` (also ``dsmc-check run`` and
``python -m dsmc_check run``).  Physics: PHYSICS.md sections 2, 4, 5, 11, 12.
Importing the package is cheap: ``run`` (numba kernels) is imported on first use.
"""
__all__ = ["run"]


def __getattr__(name):
    if name == "run":
        from .homogeneous import run
        return run
    raise AttributeError(f"module 'dsmc_check' has no attribute {name!r}")
