"""Pictures of a spatial DSMC dataset (matplotlib, imported lazily).

:func:`plot_snapshot`: the final positions, coloured by species (the paper's Fig.-9-style view
of clustering), next to the time-averaged density field of each species and C(r) with its local
slope.  Works on the dataset returned by :func:`dsmc_check.spatial.run` (or read back from netCDF).
"""
from __future__ import annotations

import numpy as np

__all__ = ["plot_snapshot"]


def plot_snapshot(ds, path=None, max_points: int = 20_000, panels: str = "all"):
    """Draw the positions snapshot (``panels="positions"``) or positions, density fields and
    C(r) (``"all"``); save to ``path`` if given; returns the matplotlib Figure."""
    import matplotlib.pyplot as plt

    if "position" not in ds:
        raise ValueError("dataset has no 'position' variable: not a spatial DSMC result")
    names = [str(s) for s in ds.species.values]
    ns = len(names)
    pos = np.asarray(ds["position"].values)
    spc = np.asarray(ds["particle_species"].values)
    box = _box(ds, pos)
    stride = max(1, int(np.ceil(pos.shape[0] / max_points)))
    ncols = 1 if panels == "positions" else 2 + ns
    fig, axes = plt.subplots(1, ncols, figsize=(4.2 * ncols, 4.2), squeeze=False)
    ax = axes[0][0]
    colors = plt.cm.tab10(np.arange(ns))
    for i in range(ns):
        sel = np.flatnonzero(spc == i)[::stride]
        ax.scatter(pos[sel, 0], pos[sel, 1], s=1.5, color=colors[i], label=names[i],
                   rasterized=True, linewidths=0)
    ax.set_xlim(0, box[0])
    ax.set_ylim(0, box[1])
    ax.set_aspect("equal")
    ax.set_title(f"positions at the end ({pos.shape[0]} shown / {stride})"
                 if stride > 1 else "positions at the end")
    ax.legend(loc="upper right", markerscale=6, fontsize=8)
    if panels != "positions":
        for i in range(ns):
            a = axes[0][1 + i]
            field = np.asarray(ds["density_field"].values[i])
            im = a.imshow(field, origin="lower", extent=(0, box[0], 0, box[1]), cmap="viridis")
            fig.colorbar(im, ax=a, shrink=0.8)
            a.set_title(f"time-averaged n({names[i]})")
        a = axes[0][-1]
        r = ds["r"].values
        a.loglog(r, ds["correlation"].values, "k-", label="C(r)")
        a.loglog(r, ds["correlation_ideal"].values, "k:", label="ideal gas")
        lo, hi = _fit_range(ds)
        a.axvspan(lo, hi, color="0.9")
        d2 = float(ds["correlation_dimension"])
        d2e = float(ds["correlation_dimension_stderr"])
        a.set_title(f"C(r), d2 = {d2:.3f} +- {d2e:.3f}")
        a.set_xlabel("r")
        a.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _box(ds, pos):
    import json
    try:
        return json.loads(ds.attrs["space"])["box"]
    except (KeyError, ValueError):
        return list(pos.max(axis=0))


def _fit_range(ds):
    import json
    try:
        return tuple(json.loads(ds.attrs["correlation_fit_range"]))
    except (KeyError, ValueError):
        r = ds["r"].values
        return r[0], r[-1]
