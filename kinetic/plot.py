"""Figures of any project output (``kinetic plot OUT.nc``): PNG files via matplotlib (Agg).

What is drawn depends on the file (``attrs["method"]``):

* grid, dsmc, compare -- ``<stem>_pdf.png``: rescaled pdfs of one velocity component
  ``w = v_x / sqrt(T_i/m_i)`` (unit variance) on a log axis against the Gaussian
  ``exp(-w^2/2)/sqrt(2 pi)`` (the paper's Figs. 5-7 style), one panel per species, one line per
  method; ``<stem>_speed.png``: the speed pdf rescaled to unit variance,
  ``x = c / sqrt(<c^2>)``, against the Maxwellian speed pdf of the same variance;
  ``<stem>_tail.png``: the local tail exponent ``b(c) = d ln phi / d ln c`` with
  ``phi = -ln(f(c)/f(0))`` (docs/physics.md#observables): from the grid solver's ``f`` on its nodes (line), its
  ``tail_exponent(c_tail)`` diagnostics (markers), and from the DSMC speed histogram where each
  bin has at least 100 counts; reference lines at 2 (Maxwellian) and 3/2.
* closure -- ``<stem>_temperature.png``: the partial temperatures per species.
* sweep -- ``<stem>_<var>.png`` for ``temperature_ratio`` (or ``--var``): the quantity against
  the first sweep axis, one curve per value of the second axis (the paper's Fig. 2 style),
  solid lines with markers for the grid/DSMC, dashed for the closure, error bars where an
  uncertainty is stored.

Axes are labelled from the variables' ``long_name`` and ``units``.  matplotlib is imported
lazily; without it :func:`plot_file` raises ``RuntimeError`` with the install hint.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["plot_file", "plot_dataset", "label"]



def _style(method: str) -> dict:
    """Matplotlib style of a registered method (without its legend label)."""
    from .methods import METHODS
    m = METHODS.get(method)
    return {k: v for k, v in (m.style if m else {}).items() if k != "label"}


def _mpl():
    try:
        import matplotlib
    except ImportError:
        raise RuntimeError("kinetic plot needs matplotlib: pip install matplotlib") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def label(da, fallback: str = "") -> str:
    """Axis label ``long_name [units]`` from a DataArray's CF attributes (a long name's
    parenthesised remarks are left out of the label when it is longer than 40 characters)."""
    name = str(da.attrs.get("long_name", fallback or getattr(da, "name", "") or ""))
    if len(name) > 40 and " (" in name:
        name = name[:name.index(" (")]
    units = da.attrs.get("units", "")
    return f"{name} [{units}]" if units else str(name)


def _methods(ds):
    if "method" in ds.dims:
        return [str(m) for m in ds["method"].values]
    return [ds.attrs.get("method", "?")]


def _sel(da, method, many):
    return da.sel({"method": method}) if many and "method" in da.dims else da


def _method_label(m: str) -> str:
    from .methods import METHODS
    return METHODS[m].style.get("label", m) if m in METHODS else m


def _reference_pdf(what: str, d: int, x):
    """The Gaussian (component) or Maxwellian (speed) pdf at unit variance."""
    if what == "component":
        return np.exp(-x ** 2 / 2) / math.sqrt(2 * math.pi)
    return 2 * (d / 2) ** (d / 2) / math.gamma(d / 2) * x ** (d - 1) * np.exp(-d * x ** 2 / 2)


def _pdf_curves(ds, what, k):
    """x, and per method (pdf, one-sigma error or None) of species k, at unit variance."""
    d = int(ds.attrs.get("dimension", 2))
    many = "method" in ds.dims
    var = "component_pdf" if what == "component" else "speed_pdf"
    counts = "component_counts" if what == "component" else "speed_counts"
    s = 1.0 if what == "component" else math.sqrt(2.0 / d)
    x = (ds["w_bin"].values if what == "component" else ds["c_bin"].values * s)
    out = {}
    for m in _methods(ds):
        if var not in ds:
            continue
        y = np.asarray(_sel(ds[var], m, many).isel(species=k).values, float) / s
        if not np.any(np.isfinite(y) & (y > 0)):
            continue
        err = None
        if counts in ds:
            n = np.asarray(_sel(ds[counts], m, many).isel(species=k).values, float)
            if np.any(n > 0):
                with np.errstate(divide="ignore", invalid="ignore"):
                    err = np.where(n > 0, y / np.sqrt(n), np.nan)
        out[m] = (np.where(y > 0, y, np.nan), err)
    return x, out


def _pdf_figure(ds, plt, what: str):
    """Component (what="component") or speed pdfs at unit variance per species, with Poisson
    error bars on histograms and a lower panel of the ratio to the Gaussian / Maxwellian."""
    species = [str(s) for s in ds["species"].values]
    d = int(ds.attrs.get("dimension", 2))
    fig, axes = plt.subplots(2, len(species), figsize=(4.6 * len(species), 5.2), squeeze=False,
                             sharex="col", gridspec_kw={"height_ratios": [3, 1]})
    ref_name = "Gaussian" if what == "component" else "Maxwellian"
    for k, sp in enumerate(species):
        ax, rax = axes[0, k], axes[1, k]
        x, curves = _pdf_curves(ds, what, k)
        xs = np.linspace(x.min() if what == "component" else 0.0, x.max(), 400)
        ax.semilogy(xs, _reference_pdf(what, d, xs), "k:", lw=1, label=ref_name)
        rax.axhline(1.0, color="k", ls=":", lw=1)
        for m, (y, err) in curves.items():
            st = _style(m)
            ref = _reference_pdf(what, d, x)
            if err is not None:
                ax.errorbar(x, y, yerr=err, label=_method_label(m), capsize=0, elinewidth=0.6,
                            **{kk: v for kk, v in st.items() if kk != "ls"}, ls="none")
                rax.errorbar(x, y / ref, yerr=err / ref, capsize=0, elinewidth=0.6,
                             **{kk: v for kk, v in st.items() if kk != "ls"}, ls="none")
            else:
                ax.semilogy(x, y, label=_method_label(m), **st)
                rax.plot(x, y / ref, **st)
        ax.set_yscale("log")
        ax.set_ylim(bottom=1e-9)
        ax.set_title(f"species {sp}", fontsize=9)
        ax.set_ylabel("pdf at unit variance [1]")
        rax.set_ylabel(f"ratio to {ref_name}", fontsize=8)
        rax.set_yscale("log")
        rax.set_xlabel("v_x / sqrt(<v_x^2>) [1]" if what == "component"
                       else "c / sqrt(<c^2>) [1]")
        for a in (ax, rax):
            a.grid(alpha=0.3, which="both", lw=0.4)
        ax.legend(fontsize=8)
    fig.suptitle(_title(ds), fontsize=9)
    fig.tight_layout()
    return fig


def _title(ds) -> str:
    methods = ", ".join(_method_label(m) for m in _methods(ds))
    return (f"scene {ds.attrs.get('scene_name', '')}: {methods}; "
            f"d = {ds.attrs.get('dimension', '?')}, bath recipe {ds.attrs.get('bath_recipe', '?')}")


def local_exponent(c, f):
    """``b(c) = d ln phi / d ln c`` with ``phi = -ln(f/f(0))`` (f(0) extrapolated from the
    first node); nan where phi <= 0 or f <= 0.  c, f: 1-D arrays."""
    c, f = np.asarray(c, float), np.asarray(f, float)
    ok = (f > 0) & np.isfinite(f) & (c > 0)
    c, f = c[ok], f[ok]
    if c.size < 3:
        return c, np.full(c.size, np.nan)
    # f(0): quadratic extrapolation in c^2 from the first nodes (f is even in v)
    ln0 = np.polyval(np.polyfit(c[:3] ** 2, np.log(f[:3]), 1), 0.0)
    phi = ln0 - np.log(f)
    with np.errstate(invalid="ignore", divide="ignore"):
        b = np.gradient(np.log(np.where(phi > 0, phi, np.nan)), np.log(c))
    return c, b


def _tail_figure(ds, plt):
    species = [str(s) for s in ds["species"].values]
    d = int(ds.attrs.get("dimension", 2))
    many = "method" in ds.dims
    methods = _methods(ds)
    fig, axes = plt.subplots(1, len(species), figsize=(4.6 * len(species), 4.0), squeeze=False)
    for k, sp in enumerate(species):
        ax = axes[0, k]
        if "f" in ds and "c" in ds.coords:
            c = ds["c"].isel(species=k).values
            cc, b = local_exponent(c, ds["f"].isel(species=k).values)
            sel = cc > 0.5
            ax.plot(cc[sel], b[sel], "-", color="C1", label="grid, from f on its nodes")
        if "tail_exponent" in ds:
            for m in methods:
                y = np.asarray(_sel(ds["tail_exponent"], m, many).isel(species=k).values, float)
                if np.any(np.isfinite(y)):
                    ax.plot(ds["c_tail"].values, y, "o", color="C1", mfc="none",
                            label=f"{m}: tail_exponent(c_tail)")
        if "dsmc" in methods and "speed_counts" in ds:
            cnt = np.asarray(_sel(ds["speed_counts"], "dsmc", many).isel(species=k).values, float)
            pdf = np.asarray(_sel(ds["speed_pdf"], "dsmc", many).isel(species=k).values, float)
            cb = ds["c_bin"].values
            fc = pdf / cb ** (d - 1)
            cc, b = local_exponent(cb, np.where(cnt >= 100, fc, np.nan))
            sel = cc > 0.5
            ax.plot(cc[sel], b[sel], "s", ms=3, mfc="none", color="C0",
                    label="dsmc, from the speed histogram (bins >= 100 counts)")
        ax.axhline(2.0, color="k", ls=":", lw=1, label="Maxwellian (2)")
        ax.axhline(1.5, color="grey", ls="--", lw=1, label="3/2")
        ax.set_xlabel(label(ds["c_tail"]) if "c_tail" in ds else "reduced speed c [1]")
        ax.set_ylabel("local tail exponent b(c) = d ln phi / d ln c [1]")
        ax.set_xscale("log")
        from matplotlib.ticker import NullFormatter, ScalarFormatter
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(0.8, 2.6)
        ax.set_title(f"species {sp}")
        ax.grid(alpha=0.3, which="both", lw=0.4)
        ax.legend(fontsize=7)
    fig.suptitle(_title(ds), fontsize=9)
    fig.tight_layout()
    return fig


def _methods_figure(ds, plt):
    """Partial temperatures of every method of a compare dataset, with one-sigma bars."""
    from .methods import METHODS
    fig, ax = plt.subplots(figsize=(4.8, 3.6))
    methods = [str(m) for m in ds["method"].values]
    species = [str(s) for s in ds["species"].values]
    x = np.arange(len(species))
    width = 0.8 / max(1, len(methods))
    for k, m in enumerate(methods):
        y = ds["temperature"].sel({"method": m}).values
        err = (ds["temperature_stderr"].sel({"method": m}).values
               if "temperature_stderr" in ds else None)
        lab = METHODS[m].style.get("label", m) if m in METHODS else m
        ax.bar(x + (k - (len(methods) - 1) / 2) * width, y, width, yerr=err, capsize=2,
               label=lab)
    ax.set_xticks(x, species)
    ax.axhline(1.0, color="k", ls=":", lw=1, label="bath temperature")
    ax.set_ylabel("partial temperature T_i / T_b")
    ax.set_xlabel("species")
    ax.legend(fontsize=8)
    fig.suptitle(_title(ds), fontsize=9)
    fig.tight_layout()
    return fig


def _closure_figure(ds, plt):
    fig, ax = plt.subplots(figsize=(4.5, 3.6))
    names = [str(s) for s in ds["species"].values]
    ax.bar(names, ds["temperature"].values, color="C0")
    ax.axhline(1.0, color="k", ls=":", lw=1, label="T_b")
    ax.set_ylabel(label(ds["temperature"]))
    ax.set_xlabel("species")
    if "temperature_ratio" in ds:
        ax.set_title(f"T_1/T_2 = {float(ds['temperature_ratio']):.4f}", fontsize=9)
    ax.legend(fontsize=8)
    fig.suptitle(_title(ds), fontsize=9)
    fig.tight_layout()
    return fig


def _sweep_figure(ds, plt, var: str, x: str | None = None, hue: str | None = None):
    axes_meta = json.loads(ds.attrs.get("sweep_axes", "[]"))
    names = [a["name"] for a in axes_meta]
    if var not in ds:
        raise ValueError(f"--var {var!r}: not in the file (have: "
                         f"{', '.join(v for v in ds.data_vars)})")
    if ds.attrs.get("sweep_mode") == "list":
        x = x or names[0]
        da_all = ds.swap_dims({"point": x}) if x != "point" else ds
        ds, names = da_all, [x]
    x = x or (names[-1] if len(names) > 1 else names[0])
    rest = [n for n in names if n != x]
    hue = hue or (rest[0] if rest else None)
    if hue is not None and hue not in names:
        raise ValueError(f"--hue {hue!r}: not a sweep axis ({', '.join(names)})")
    if x not in names:
        raise ValueError(f"--x {x!r}: not a sweep axis ({', '.join(names)})")
    others = [n for n in rest if n != hue]
    da = ds[var]
    err = next((ds[var + sfx] for sfx in ("_stderr", "_error", "_err") if var + sfx in ds), None)
    for n in others:   # further axes: first value
        da = da.isel({n: 0})
        err = err.isel({n: 0}) if err is not None else None
    panels = [None]
    if "species" in da.dims:
        panels = list(range(da.sizes["species"]))
    methods = _methods(ds)
    many = "method" in da.dims
    fig, axs = plt.subplots(1, len(panels), figsize=(5.6 * len(panels), 4.4), squeeze=False)
    hv = ds[hue].values if hue else [None]
    for p, ip in enumerate(panels):
        ax = axs[0, p]
        for j, h in enumerate(hv):
            color = f"C{j % 10}"
            for m in methods:
                y = _sel(da, m, many)
                e = _sel(err, m, many) if err is not None else None
                if ip is not None:
                    y = y.isel(species=ip)
                    e = e.isel(species=ip) if e is not None else None
                if h is not None:
                    y = y.sel({hue: h})
                    e = e.sel({hue: h}) if e is not None else None
                st = _style(m)
                lab = (f"{hue} = {h:g}" if h is not None else "") + \
                    (f" ({m})" if many else "")
                if m == "closure" and many:
                    lab = None if j else "closure (dashed)"
                    st["color"] = color
                    ax.plot(ds[x].values, y.values, label=lab, **st)
                    continue
                yv = np.asarray(y.values, float)
                ev = np.asarray(e.values, float) if e is not None else None
                if ev is not None and np.any(np.isfinite(ev) & (ev > 0)):
                    ax.errorbar(ds[x].values, yv, yerr=np.where(np.isfinite(ev), ev, 0),
                                color=color, label=lab, capsize=2, **st)
                else:
                    ax.plot(ds[x].values, yv, color=color, label=lab, **st)
        ax.set_xlabel(label(ds[x]))
        ax.set_ylabel(label(da))
        if ip is not None:
            ax.set_title(f"species {ds['species'].values[ip]}", fontsize=9)
        ax.grid(alpha=0.3, lw=0.4)
        if ax.get_legend_handles_labels()[1]:
            ax.legend(fontsize=7, ncol=1)
    sub = ", ".join(f"{n} = {ds[n].values[0]:g}" for n in others)
    fig.suptitle(f"sweep {ds.attrs.get('sweep_name', '')} ({ds.attrs.get('methods', '')}"
                 f"{'; ' + sub if sub else ''})", fontsize=9)
    fig.tight_layout()
    return fig


def _sweep_defaults(ds) -> list:
    """The variables a sweep file is drawn for by default: the temperature ratio (or the
    temperatures of one species), a2, and the walled box's density-maximum height."""
    first = "temperature_ratio" if "temperature_ratio" in ds else "temperature"
    out = [v for v in (first, "a2", "density_max_height") if v in ds]
    return out or [next(iter(ds.data_vars))]


def plot_dataset(ds, stem, var: str | None = None, x: str | None = None,
                 hue: str | None = None) -> list:
    """Write the figures of dataset ``ds`` as ``<stem>_<kind>.png``; return the paths."""
    plt = _mpl()
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    method = ds.attrs.get("method", "")
    figs = []
    if method == "sweep" or "sweep_axes" in ds.attrs:
        for v in ([var] if var else _sweep_defaults(ds)):
            figs.append((v, _sweep_figure(ds, plt, v, x, hue)))
    elif "height" in ds.dims:
        from .plot_profiles import profile_figure, strip_figure
        figs.append(("profiles", profile_figure(ds, plt, _title(ds))))
        if "strip_pdf" in ds:
            figs.append(("strips", strip_figure(ds, plt, _title(ds))))
    elif "position" in ds:
        from dsmc_check.spatial.plot import plot_snapshot
        figs.append(("snapshot", plot_snapshot(ds)))
        if "component_pdf" in ds:
            figs.append(("pdf", _pdf_figure(ds, plt, "component")))
    elif method == "closure":
        figs.append(("temperature", _closure_figure(ds, plt)))
    else:
        if "component_pdf" in ds:
            figs.append(("pdf", _pdf_figure(ds, plt, "component")))
        if "speed_pdf" in ds:
            figs.append(("speed", _pdf_figure(ds, plt, "speed")))
        if "f" in ds or "tail_exponent" in ds or "speed_counts" in ds:
            figs.append(("tail", _tail_figure(ds, plt)))
        if not figs and "temperature" in ds:
            figs.append(("temperature", _methods_figure(ds, plt) if "method" in ds.dims
                         else _closure_figure(ds, plt)))
    paths = []
    for kind, fig in figs:
        p = stem.with_name(f"{stem.name}_{kind}.png")
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def plot_file(path, output=None, var=None, x=None, hue=None) -> list:
    """Figures of the netCDF file ``path``.  output: None (next to the file, stem of the file),
    a folder, or a path whose stem is used as prefix.  Returns the PNG paths."""
    from .dataset import open_dataset

    _mpl()
    ds = open_dataset(path)
    path = Path(path)
    if output is None:
        stem = path.with_suffix("")
    else:
        out = Path(output)
        if out.is_dir() or str(output).endswith("/"):
            stem = out / path.stem
        else:
            stem = out.with_suffix("") if out.suffix.lower() == ".png" else out
    return plot_dataset(ds, stem, var=var, x=x, hue=hue)
