"""The homogeneous DSMC's dataset builder, called for the spatial and fixed-rate drivers.

One place that adapts a record of per-sample moments, energies and histograms (the keys of
``dsmc_check.homogeneous.simulate``) to the homogeneous statistics and dataset code, so that every
DSMC variant reports T_i, T_1/T_2, a2, a3, pdfs, residuals and batch-means errors computed by the
same code.  Record keys the homogeneous kernel has and these drivers do not (majorant raises,
per-axis records) are filled with their neutral values.
"""
from __future__ import annotations

import numpy as np

__all__ = ["homogeneous_dataset"]


def homogeneous_dataset(scene, system, rec, cfg, wall):
    """Dataset of the homogeneous driver for one record ``rec`` (see module docstring)."""
    from kinetic import dataset as kd

    P = system.npairs.size
    rec.setdefault("n_raise", np.zeros(P, dtype=np.int64))
    rec.setdefault("gmax_max", np.zeros(P))
    rec.setdefault("drift_t", None)
    rec.setdefault("axis_t", None)
    from .. import analysis
    return analysis.dataset(scene, system, [rec], cfg, wall, kd)
