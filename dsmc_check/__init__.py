"""dsmc_check: continuous-time homogeneous DSMC that cross-checks the kinetic grid solver.

Front door: :func:`dsmc_check.homogeneous.run` (also ``dsmc-check run`` and
``python -m dsmc_check run``).  Physics: shared/PHYSICS.md sections 2, 4, 5.
"""
from .homogeneous import run  # noqa: F401

__all__ = ["run"]
