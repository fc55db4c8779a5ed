"""Post-processing of the spatial DSMC's samples (numpy only): C_ab(r), d_2, S(k), batch errors.

* Cumulative pair correlation (paper, Sec. III B):
  ``C_ab(r) = (1/(N(N-1))) sum_{i in a} sum_{j in b, j != i} Theta(r - |x_i - x_j|)``, estimated
  from M_a randomly chosen centres of species a as ``(N_a / M_a) counts_ab(r) / (N(N-1))``;
  the total ``C(r) = sum_ab C_ab(r)``.  An ideal gas (uniform, independent positions) has
  ``C_ab(r) = N_a N_b' / (N(N-1)) * V_d(r) / V`` (N_b' = N_b - delta_ab) for r below L/2,
  ``V_d(r) = pi r^2`` (2-D) or ``4 pi r^3 / 3`` (3-D).
* Local slope ``D(r) = d ln C / d ln r`` (centred differences on the log grid) and the
  correlation dimension ``d_2``: least-squares slope of ``ln C`` against ``ln r`` over a stated
  range ``[r_lo, r_hi]``; its error by batch means (a fit per batch of snapshots).
* Structure factor of species i: ``S_i(k) = <|rho_i(k)|^2> / N_i``, ``rho_i(k) = sum_a
  exp(-i k.x_a)``, from nearest-grid-point counts on a fine grid (for independent positions the
  aliased NGP window sums to 1, so an ideal gas gives S = 1 at every k), averaged over shells of
  ``|k| L / (2 pi)`` (integer shells 1, 2, ...).
"""
from __future__ import annotations

import math

import numpy as np

from .. import statistics as st

__all__ = ["correlation", "local_slope", "fit_slope", "structure_factor_shells",
           "batch_error", "ideal_correlation"]


def correlation(counts, n_species_total, n_centres):
    """``C_ab(r)`` (..., S, S, R) from pair counts (..., S_a, S_b, R) summed over the centres of
    species a; ``n_species_total`` (S,) N_a, ``n_centres`` (S,) M_a."""
    counts = np.asarray(counts, dtype=np.float64)
    na = np.asarray(n_species_total, dtype=np.float64)
    ma = np.asarray(n_centres, dtype=np.float64)
    n = na.sum()
    scale = np.where(ma > 0, na / np.where(ma > 0, ma, 1.0), 0.0) / (n * (n - 1.0))
    return counts * scale[:, None, None]


def ideal_correlation(r, counts, box):
    """Ideal-gas C_ab(r) (S, S, R) for species counts ``counts`` (S,) in the box (r < L/2)."""
    counts = np.asarray(counts, dtype=np.float64)
    d = len(box)
    vol = float(np.prod(box))
    n = counts.sum()
    pairs = counts[:, None] * counts[None, :] - np.diag(counts)
    vd = math.pi * np.asarray(r) ** 2 if d == 2 else 4.0 * math.pi * np.asarray(r) ** 3 / 3.0
    return pairs[:, :, None] / (n * (n - 1.0)) * vd[None, None, :] / vol


def local_slope(r, c):
    """``d ln C / d ln r`` along the last axis (centred differences; nan where C <= 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        lc = np.where(np.asarray(c) > 0, np.log(c), np.nan)
    return np.gradient(lc, np.log(r), axis=-1)


def fit_slope(r, c, r_lo, r_hi):
    """Least-squares slope of ln C against ln r for r_lo <= r <= r_hi (last axis of c)."""
    r = np.asarray(r)
    sel = (r >= r_lo * (1 - 1e-12)) & (r <= r_hi * (1 + 1e-12))
    if sel.sum() < 2:
        return np.full(np.shape(c)[:-1], np.nan)
    lr = np.log(r[sel])
    with np.errstate(divide="ignore", invalid="ignore"):
        lc = np.log(np.asarray(c)[..., sel])
    lr0 = lr - lr.mean()
    return (lc - lc.mean(axis=-1, keepdims=True)) @ lr0 / (lr0 @ lr0)


def structure_factor_shells(counts, ng, box, n_shells):
    """Per snapshot, S_i(k) on shells 1..n_shells of ``|n|`` (k = 2 pi n / L): returns (S,
    n_shells).  ``counts`` (S, prod(ng)) NGP grid counts (flat index as density_counts)."""
    counts = np.asarray(counts, dtype=np.float64)
    ns = counts.shape[0]
    d = len(ng)
    shape = tuple(int(g) for g in reversed(ng))        # flat i_0 + ng_0 i_1: last axis is x
    grids = [np.fft.fftfreq(int(g), 1.0 / int(g)) for g in reversed(ng)]
    mesh = np.meshgrid(*grids, indexing="ij")
    kk = np.sqrt(sum(m * m for m in mesh))
    shell = np.rint(kk).astype(np.int64)
    out = np.full((ns, n_shells), np.nan)
    for i in range(ns):
        ni = counts[i].sum()
        if ni <= 0:
            continue
        rho = np.fft.fftn(counts[i].reshape(shape))
        p = (rho.real ** 2 + rho.imag ** 2) / ni
        for s in range(1, n_shells + 1):
            sel = shell == s
            if sel.any():
                out[i, s - 1] = p[sel].mean()
    assert d == len(shape)
    return out


def batch_error(series, k0, b, nb, fn=None):
    """Mean over samples ``k0:`` of ``series`` (M, ...) and its batch-means standard error;
    with ``fn``, of ``fn(mean)`` (fn applied to every batch mean as well)."""
    series = np.asarray(series, dtype=np.float64)
    used = series[k0:]
    if used.shape[0] == 0:
        shape = np.shape(fn(series[:1].mean(axis=0))) if fn else series.shape[1:]
        return np.full(shape, np.nan), np.full(shape, np.nan)
    f = fn if fn is not None else (lambda y: y)
    mean = f(used.mean(axis=0))
    if nb >= 2 and b * nb <= used.shape[0]:
        bv = np.array([f(y) for y in st.batch_values(used, b, nb)])
        err = np.nanstd(bv, axis=0, ddof=1) / math.sqrt(nb)
    else:
        err = np.full(np.shape(mean), np.nan)
    return mean, err
