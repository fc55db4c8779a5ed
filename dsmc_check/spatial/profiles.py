"""Height profiles of the walled box (the paper's Sec. IV, Figs. 10-12; docs: docs/spatial.md#vertical-box).

Sampling (numba, :func:`accumulate`): every snapshot adds, per height bin ``b`` (edges ``y_b``,
heights measured from ``y_ref``, the floor or the harmonic wall's mean position) and species
``i``, the sums of ``1, v_c, v_c v_k (c <= k), |v|^2, |v|^2 v_c, |v|^4``; per height *strip*
(a few wide height ranges) the histograms of every component ``v_c / s_i`` on fixed bins
(``s_i = sqrt(T_ref / m_i)``).  The sums go to one slot per batch and, for the harmonic wall,
per wall-phase bin (``omega t mod 2 pi``).

Reduction (numpy, :func:`reduce_profiles`): with ``<.>`` the pooled average over a bin's
particles and snapshots, ``u = <v>``,

    n_i(y)    = (count / n_snapshots) * weight / (bin area)           (real particles / area)
    T_i,c(y)  = m_i (<v_c^2> - u_c^2)                                 (per axis)
    T_i(y)    = (1/d) sum_c T_i,c
    a2_i(y)   = <|v - u|^4> / ((d (d + 2) / 4) (2 T_i / m_i)^2) - 1   (docs/physics.md#observables)

and ``T_1(y)/T_2(y)``; errors by batch means (the estimate from each batch's sums, standard
deviation over batches / sqrt(n_batches); batches long against the correlation time are the
caller's choice).  Bins with fewer than ``MIN_COUNT`` particles in a batch give nan there.

Height bins (:func:`height_edges`): geometric widths, the first ``ratio`` times thinner than the
last, so that the dense cold layer on the floor is resolved (alpha = 0.6, T_w = 20: most
particles lie within a few diameters of the floor) while the dilute hot gas above keeps bins
with enough particles.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..kernels import JIT_OPTIONS

__all__ = ["height_edges", "n_moments", "accumulate", "reduce_profiles", "strip_pdfs",
           "density_peak", "density_peak_batches", "MIN_COUNT", "packing_fraction",
           "DILUTE_LIMIT"]

#: fewest particles in a bin and batch for a temperature estimate
MIN_COUNT = 4


def height_edges(height: float, n_bins: int, ratio: float = 8.0) -> np.ndarray:
    """``n_bins + 1`` edges on ``[0, height]`` with geometric widths, last/first = ``ratio``."""
    if not (height > 0 and math.isfinite(height)):
        raise ValueError(f"height = {height!r}: must be a positive finite length")
    if int(n_bins) < 1:
        raise ValueError(f"n_bins = {n_bins!r}: need at least 1 bin")
    if not ratio >= 1.0:
        raise ValueError(f"ratio = {ratio!r}: allowed range [1, inf)")
    n = int(n_bins)
    if n == 1 or ratio == 1.0:
        return np.linspace(0.0, height, n + 1)
    q = ratio ** (1.0 / (n - 1))
    w = q ** np.arange(n)
    e = np.concatenate([[0.0], np.cumsum(w)])
    e *= height / e[-1]
    e[-1] = height
    return e


def n_moments(d: int) -> int:
    """Number of sums per bin: 1 + d + d (d + 1)/2 + 1 + d + 1."""
    return 1 + d + d * (d + 1) // 2 + 1 + d + 1


@njit(**JIT_OPTIONS)
def accumulate(x, v, sp, y_ref, edges, strip_edges, vscale, hist_max, sums, hists, com):
    """Add one snapshot. ``sums`` (S, nb, K) float64, ``hists`` (S, n_strips, d, n_h) int64,
    ``com`` (S,) += sum of heights (centre of mass); heights ``y = x[:, d-1] - y_ref``;
    ``vscale`` (S,) = s_i, histogram bins of ``v_c / s_i`` on ``[-hist_max, hist_max)``."""
    d = x.shape[1]
    nb = edges.shape[0] - 1
    nst = strip_edges.shape[0] - 1
    nh = hists.shape[3]
    hs = nh / (2.0 * hist_max)
    for p in range(x.shape[0]):
        i = sp[p]
        y = x[p, d - 1] - y_ref
        com[i] += y
        b = np.searchsorted(edges, y, side="right") - 1
        if b < 0:
            b = 0
        elif b >= nb:
            b = nb - 1
        k = 0
        sums[i, b, k] += 1.0
        k += 1
        v2 = 0.0
        for c in range(d):
            sums[i, b, k + c] += v[p, c]
            v2 += v[p, c] * v[p, c]
        k += d
        for c in range(d):
            for e in range(c, d):
                sums[i, b, k] += v[p, c] * v[p, e]
                k += 1
        sums[i, b, k] += v2
        k += 1
        for c in range(d):
            sums[i, b, k + c] += v2 * v[p, c]
        k += d
        sums[i, b, k] += v2 * v2
        s = np.searchsorted(strip_edges, y, side="right") - 1
        if s >= 0 and s < nst:
            for c in range(d):
                h = (v[p, c] / vscale[i] + hist_max) * hs
                if h >= 0.0 and h < nh:
                    hists[i, s, c, int(h)] += 1


def _moments_to_profiles(s, d, masses):
    """Profiles from sums ``s`` (..., S, nb, K): dict of arrays (..., S, nb)."""
    cnt = s[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = np.where(cnt > 0, 1.0 / np.where(cnt > 0, cnt, 1.0), np.nan)
        k = 1
        u = [s[..., k + c] * inv for c in range(d)]
        k += d
        m2 = np.empty(s.shape[:-1] + (d, d))
        for c in range(d):
            for e in range(c, d):
                m2[..., c, e] = m2[..., e, c] = s[..., k] * inv
                k += 1
        v2 = s[..., k] * inv
        k += 1
        v2u = [s[..., k + c] * inv for c in range(d)]
        k += d
        v4 = s[..., k] * inv
        m = masses.reshape((-1, 1))
        tc = [m * (m2[..., c, c] - u[c] ** 2) for c in range(d)]
        temp = sum(tc) / d
        uu = sum(u[c] ** 2 for c in range(d))
        uv = sum(u[c] * u[c] for c in range(d))   # <u.v> = |u|^2
        # <(u.v)^2> = u_c u_e <v_c v_e>
        uvuv = sum(u[c] * u[e] * m2[..., c, e] for c in range(d) for e in range(d))
        v2uv = sum(u[c] * v2u[c] for c in range(d))
        c4 = v4 + 4.0 * uvuv + uu * uu - 4.0 * v2uv + 2.0 * v2 * uu - 4.0 * uu * uv
        a2 = c4 / ((d * (d + 2) / 4.0) * (2.0 * temp / m) ** 2) - 1.0
    return dict(count=cnt, u=np.stack(u, axis=-1), t_axis=np.stack(tc, axis=-1),
                temperature=temp, a2=a2)


def reduce_profiles(batch_sums, n_snap, edges, area_per_height, weight, masses):
    """Profiles and batch-means errors from ``batch_sums`` (B, S, nb, K) with ``n_snap`` (B,)
    snapshots per batch.  Returns a dict of (S, nb) values and ``*_err`` errors for density,
    temperature, t_axis (S, nb, d), a2, and (nb,) ``ratio`` T_1/T_2 (first two species)."""
    bs = np.asarray(batch_sums, dtype=np.float64)
    nsn = np.asarray(n_snap, dtype=np.float64)
    d = _dim_from_k(bs.shape[-1])
    masses = np.asarray(masses, dtype=np.float64)
    area = area_per_height * np.diff(edges)
    tot = _moments_to_profiles(bs.sum(axis=0), d, masses)
    per = _moments_to_profiles(bs, d, masses)
    low = per["count"] < MIN_COUNT
    for key in ("temperature", "a2"):
        per[key] = np.where(low, np.nan, per[key])
    per["t_axis"] = np.where(low[..., None], np.nan, per["t_axis"])
    out = {"edges": np.asarray(edges), "centres": 0.5 * (edges[1:] + edges[:-1])}
    dens_b = bs[..., 0] / nsn[:, None, None] * weight / area
    out["density"] = bs[..., 0].sum(axis=0) / nsn.sum() * weight / area
    out["density_err"] = _sem(dens_b)
    for key in ("temperature", "a2", "t_axis"):
        out[key] = tot[key]
        out[key + "_err"] = _sem(per[key])
    if masses.size >= 2:
        with np.errstate(divide="ignore", invalid="ignore"):  # empty bins: NaN, no warning
            out["ratio"] = tot["temperature"][0] / tot["temperature"][1]
            out["ratio_err"] = _sem(per["temperature"][:, 0] / per["temperature"][:, 1])
    return out


def _dim_from_k(k: int) -> int:
    for d in (1, 2, 3):
        if n_moments(d) == k:
            return d
    raise ValueError(f"{k} sums per bin: not a known layout")


def _sem(batches):
    """Batch-means standard error over axis 0 (nan-aware; nan with fewer than 2 batches)."""
    b = np.asarray(batches, dtype=np.float64)
    ok = np.isfinite(b).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.nanstd(b, axis=0, ddof=1) if b.shape[0] > 1 else np.full(b.shape[1:], np.nan)
        return np.where(ok >= 2, sd / np.sqrt(np.maximum(ok, 1)), np.nan)


def strip_pdfs(hists, hist_max):
    """Rescaled pdfs (unit variance) of each component in each strip: ``hists`` (S, n_strips,
    d, n_h) counts of ``v / s_i``; returns ``(w_centres (S, n_strips, d, n_h), pdf, sigma)``
    where ``w = v / sigma`` and ``sigma`` is the strip's own standard deviation (in units of
    ``s_i``), computed from the same histogram."""
    h = np.asarray(hists, dtype=np.float64)
    nh = h.shape[-1]
    edges = np.linspace(-hist_max, hist_max, nh + 1)
    mid = 0.5 * (edges[1:] + edges[:-1])
    width = edges[1] - edges[0]
    tot = h.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (h * mid).sum(axis=-1, keepdims=True) / tot
        var = (h * (mid - mean) ** 2).sum(axis=-1, keepdims=True) / tot - width ** 2 / 12.0
        sigma = np.sqrt(np.maximum(var, 0.0))
        w = (mid - mean) / sigma
        pdf = h / (tot * width) * sigma
    return w, pdf, sigma[..., 0]


def density_peak(centres, density):
    """Height of the maximum of a density profile (parabola through the largest bin and its
    neighbours; the bin centre at an edge)."""
    y = np.asarray(centres, dtype=np.float64)
    n = np.asarray(density, dtype=np.float64)
    if not np.any(np.isfinite(n)):
        return math.nan
    k = int(np.nanargmax(n))
    if k == 0 or k == n.size - 1:
        return float(y[k])
    x0, x1, x2 = y[k - 1], y[k], y[k + 1]
    f0, f1, f2 = n[k - 1], n[k], n[k + 1]
    den = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (f1 - f0) + x1 * (f0 - f2) + x0 * (f2 - f1)) / den
    b = (x2 * x2 * (f0 - f1) + x1 * x1 * (f2 - f0) + x0 * x0 * (f1 - f2)) / den
    if a >= 0:
        return float(x1)
    return float(min(max(-b / (2 * a), x0), x2))


def density_peak_batches(centres, batch_counts):
    """Height of the density maximum and its batch-means standard error.

    ``batch_counts`` (B, nb): particle counts per height bin in each batch, divided by the bin
    widths (any common factor cancels).  Returns ``(peak, err)``: the peak of the pooled profile
    (:func:`density_peak`) and ``std_b(p_b) / sqrt(B)`` with ``p_b`` the peak of batch ``b``'s
    own profile (nan with fewer than 2 batches).  The maximum is not a smooth function of the
    profile (it jumps between bins): a jackknife, whose leave-one-out profiles keep the same
    largest bin, misses those jumps; the spread of the batches' own maxima also shows a maximum that the data
    do not determine (a flat profile), and errs on the safe side."""
    c = np.asarray(batch_counts, dtype=np.float64)
    peak = density_peak(centres, c.sum(axis=0))
    nb = c.shape[0]
    if nb < 2:
        return peak, math.nan
    per = np.array([density_peak(centres, c[b]) for b in range(nb)])
    return peak, float(np.nanstd(per, ddof=1) / math.sqrt(np.isfinite(per).sum()))


#: packing fraction above which a walled result's message marks the layer as not dilute
DILUTE_LIMIT = 0.1


def packing_fraction(scene, density):
    """``sum_i n_i(y) v_d sigma_i^d`` for number densities ``density`` (S, bins): the fraction
    of area (2-D) or volume (3-D) covered by the disks or spheres (``v_d = pi/4``, ``pi/6``)."""
    d = scene.dimension
    vd = math.pi / 4.0 if d == 2 else math.pi / 6.0
    sig = np.asarray([scene.sigma[i, i] for i in range(scene.n_species)], float)
    return np.nansum(np.asarray(density, float) * (vd * sig ** d)[:, None], axis=0)
