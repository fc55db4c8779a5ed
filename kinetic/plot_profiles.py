"""Figures of a walled box under gravity: height profiles with error bands, pdfs in strips."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["profile_figure", "strip_figure"]


def _band(ax, x, y, err, **kw):
    line, = ax.plot(x, y, **kw)
    if err is not None:
        ax.fill_between(x, y - err, y + err, color=line.get_color(), alpha=0.25, lw=0)


def profile_figure(ds, plt, title: str):
    """Height profiles of a walled box: n_i(y), T_i(y), T_1(y)/T_2(y) with one-sigma bands."""
    y = ds["height"].values
    species = [str(s) for s in ds["species"].values]
    panels = [("density_profile", "number density n_i(y) [1/area]", True),
              ("temperature_profile", "partial temperature T_i(y) [reduced units]", False)]
    if "temperature_ratio_profile" in ds:
        panels.append(("temperature_ratio_profile", "T_1(y) / T_2(y) [1]", False))
    fig, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels), 3.8), squeeze=False)
    for ax, (var, lab, logy) in zip(axes[0], panels):
        err = var + "_err"
        if "species" in ds[var].dims:
            for k, sp in enumerate(species):
                e = ds[err].isel(species=k).values if err in ds else None
                _band(ax, y, ds[var].isel(species=k).values, e, label=f"species {sp}")
            ax.legend(fontsize=8)
        else:
            v = ds[var].values
            _band(ax, y, v, ds[err].values if err in ds else None, color="k")
            ax.set_ylim(0.0, max(1.2, 1.5 * float(np.nanpercentile(v, 90))))
        ax.set_xlabel("height y [1]")
        ax.set_ylabel(lab)
        if logy:
            ax.set_yscale("log")
        ax.grid(alpha=0.3, lw=0.4)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def strip_figure(ds, plt, title: str):
    """Pdfs of v_x and v_y at unit variance in height strips, against the Gaussian."""
    axes_names = [str(a) for a in ds["axis"].values]
    species = [str(s) for s in ds["species"].values]
    fig, axes = plt.subplots(len(species), len(axes_names),
                             figsize=(4.4 * len(axes_names), 3.4 * len(species)), squeeze=False)
    edges = ds["strip_edges"].values
    for i, sp in enumerate(species):
        for c, an in enumerate(axes_names):
            ax = axes[i, c]
            for k in range(ds.sizes["strip"]):
                w = ds["strip_w"].isel(species=i, strip=k, axis=c).values
                p = ds["strip_pdf"].isel(species=i, strip=k, axis=c).values
                ax.semilogy(w, np.where(p > 0, p, np.nan), lw=1,
                            label=f"{edges[k]:g} <= y < {edges[k + 1]:g}")
            ws = np.linspace(-6, 6, 300)
            ax.semilogy(ws, np.exp(-ws ** 2 / 2) / math.sqrt(2 * math.pi), "k:", label="Gaussian")
            ax.set_ylim(1e-6, 1)
            ax.set_xlabel(f"v_{an} / sqrt(<v_{an}^2>) in the strip [1]")
            ax.set_ylabel("pdf [1]")
            ax.set_title(f"species {sp}, v_{an}", fontsize=9)
            ax.grid(alpha=0.3, which="both", lw=0.4)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
