"""Spatial DSMC (positions, cell lists, periodic box with the bath; walls and gravity in walls.py).

Front door: :func:`dsmc_check.spatial.run` (same signature as :func:`dsmc_check.homogeneous.run`).
Engine and the stream-function interface: :mod:`dsmc_check.spatial.engine`.
"""
from .driver import run  # noqa: E402,F401

__all__ = ["run"]
