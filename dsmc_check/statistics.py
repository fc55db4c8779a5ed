"""Time-series statistics of a DSMC run: autocorrelation time, equilibration, batch means.

* Integrated autocorrelation time ``tau_int = 1/2 + sum_{k>=1} rho(k)``, summed up to Sokal's
  automatic window ``W`` (smallest W with ``W >= c tau_int(W)``, c = 5); A. D. Sokal, "Monte Carlo
  methods in statistical mechanics" (Cargese lectures, 1996), section 3.  In units of samples.
* Equilibration by MSER-5 (White, Simulation 69, 323 (1997); Franklin & White 2008): the
  truncation point ``k`` minimising ``var(x[k:]) / (M - k)^2`` over batch means of 5 samples,
  searched over the first half of the series.  A minimum at the edge of the search range means
  the series did not equilibrate within the run.
* Batch means: the standard error of ``f(<x>)`` from ``n_b`` non-overlapping batches of length
  ``b``: ``stderr = std_b(f(batch means)) / sqrt(n_b)``, with ``b`` about 10 ``tau_int``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["integrated_autocorrelation_time", "mser_truncation", "choose_batches",
           "batch_values", "batch_plan", "BatchPlan", "BATCH_METHOD"]

from dataclasses import dataclass


def integrated_autocorrelation_time(x, c: float = 5.0, bias_correct: bool = False) -> float:
    """Integrated autocorrelation time of the series ``x`` (samples), Sokal's windowing.

    ``tau_int = 1/2 + sum_{k=1}^{W} rho(k)``; ``tau_int = 0.5`` for uncorrelated samples.
    Returns nan for fewer than 4 samples and 0.5 for a constant series.
    ``bias_correct``: the autocovariances of a series whose own mean was subtracted are low by
    the variance of that mean, ``2 tau sigma^2 / n``, at every lag (Priestley, Spectral
    Analysis and Time Series (1981), sec. 5.3), so ``rho_hat(k) = (rho(k) - 2 tau/n) /
    (1 - 2 tau/n)``; summed over the window and solved for tau this gives
    ``tau = tau_hat / (1 - (2 W - 2 tau_hat + 1) / n)`` (denominator at least 1/2).  Matters
    for short series (n of tens of tau); a few per cent beyond a thousand samples.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    if n < 4:
        return math.nan
    y = x - x.mean()
    var = float(np.dot(y, y)) / n
    if var <= 0.0:
        return 0.5
    nfft = 1 << (2 * n - 1).bit_length()
    fy = np.fft.rfft(y, nfft)
    acov = np.fft.irfft(fy * np.conj(fy), nfft)[:n] / n
    rho = acov / acov[0]
    tau = 0.5
    for w in range(1, n):
        tau += rho[w]
        if w >= c * tau:
            break
    tau = max(tau, 0.5)
    if bias_correct:
        tau /= max(0.5, 1.0 - (2.0 * w - 2.0 * tau + 1.0) / n)
    return float(tau)


def mser_truncation(x, batch: int = 5) -> tuple[int, bool]:
    """MSER-``batch`` truncation index (in samples) and whether the series equilibrated.

    Minimises ``sum_{k>=j} (y_k - ybar_j)^2 / (m - j)^2`` over batch means ``y`` of ``batch``
    samples, for ``j`` in the first half of the batches.  ``equilibrated`` is False when the
    minimum lies at the end of that range (the transient fills at least half of the run).
    """
    x = np.asarray(x, dtype=np.float64)
    m = x.size // batch
    if m < 4:
        return 0, x.size >= 2
    y = x[: m * batch].reshape(m, batch).mean(axis=1)
    # suffix sums for var of y[j:]
    s1 = np.cumsum(y[::-1])[::-1]
    s2 = np.cumsum((y * y)[::-1])[::-1]
    cnt = np.arange(m, 0, -1, dtype=np.float64)
    sse = s2 - s1 * s1 / cnt
    jmax = m // 2
    stat = sse[: jmax + 1] / cnt[: jmax + 1] ** 2
    j = int(np.argmin(stat))
    return j * batch, j < jmax


def choose_batches(n: int, tau: float, factor: float = 10.0, min_batches: int = 16,
                   min_factor: float = 4.0):
    """Batch length ``b ~ factor * tau_int`` (samples) and number of batches for ``n`` samples.

    If fewer than ``min_batches`` batches of that length fit, ``b = n // min_batches`` is used;
    ``adequate`` is False when that is shorter than ``min_factor * tau_int`` (the error bar may
    then be too small).  Returns ``(b, n_batches, adequate)``.
    """
    if n < 2:
        return max(n, 1), min(n, 1), False
    if not np.isfinite(tau):
        tau = 0.5
    b = max(1, int(math.ceil(factor * tau)))
    nb = n // b
    if nb < min_batches:
        nb = min(n, min_batches)
        b = max(1, n // nb)
        nb = n // b
    return b, nb, b >= min_factor * tau


def batch_values(series: np.ndarray, b: int, nb: int) -> np.ndarray:
    """Means of ``nb`` consecutive batches of length ``b`` taken from the END of ``series``
    along axis 0 (so the dropped remainder is at the start, next to the transient)."""
    series = np.asarray(series)
    use = series[series.shape[0] - b * nb:]
    return use.reshape((nb, b) + series.shape[1:]).mean(axis=1)


#: how the standard errors are made (the dataset's ``stderr_method`` attribute)
BATCH_METHOD = ("batch means over replicas, batch length about 10 integrated autocorrelation "
                "times (at least 8 batches), times the first-order bias correction "
                "(1 - tau_int/b)^(-1/2); status 1 below 100 tau_int of samples")

#: a run is trusted (status 0) with at least this many integrated autocorrelation times of
#: used samples per replica (10 batches of 10 tau_int)
MIN_TAUS = 100.0
#: fewest batches per replica (8 batches: the standard error's own relative scatter is about
#: 1/sqrt(2 * 7) = 27 %)
MIN_BATCHES = 8


@dataclass(frozen=True)
class BatchPlan:
    """Batch length (samples), batches per replica, whether they are long and many enough,
    the factor applied to the batch-means standard error, and the message if not adequate."""

    length: int
    batches: int
    adequate: bool
    inflation: float = 1.0
    message: str = ""


def batch_plan(n: int, tau: float, replicas: int = 1) -> BatchPlan:
    """Batches for ``n`` used samples per replica and integrated autocorrelation time ``tau``.

    Batch length ``b = ceil(10 tau)``; if fewer than :data:`MIN_BATCHES` batches of that length
    fit, ``b = n // MIN_BATCHES``.  The batch-means variance of batches of length b is low by
    about ``tau/b`` (for ``rho(k) = exp(-k/tau)``: ``var(batch mean) = (2 tau sigma^2 / b)
    (1 - tau/b (1 - e^(-b/tau)))``; Flegal & Jones, Ann. Stat. 38, 1034 (2010) on batch-means
    consistency), so the standard error is multiplied by ``(1 - tau/b)^(-1/2)`` (b at least
    2 tau for the factor).  Adequate (status 0) with at least :data:`MIN_TAUS` tau of samples
    per replica; otherwise the message says what is missing.  (Why not fewer samples: ``tau``
    itself is estimated low from a short series, and MSER truncation of a short stationary
    series cuts its early fluctuations; measured on the elastic 1:10 mixture, 186 samples of
    tau ~ 3.3: seed scatter 1.7-2.0x the error of 16 batches.)
    """
    if n < 2:
        return BatchPlan(max(n, 1), min(n, 1), False, 1.0, "fewer than 2 samples")
    t = tau if np.isfinite(tau) else 0.5
    b = max(1, int(math.ceil(10.0 * t)))
    if n // b < MIN_BATCHES:
        b = max(1, n // MIN_BATCHES)
    nb = n // b
    infl = 1.0 / math.sqrt(1.0 - min(t / b, 0.5))
    adequate = n >= MIN_TAUS * t and np.isfinite(tau)
    msg = "" if adequate else (
        f"only {n} samples after equilibration for tau_int = {t:.3g} samples ({n / t:.3g} "
        f"tau_int, {MIN_TAUS:g} needed): error bars from {nb} batches of {b / t:.2g} tau_int "
        f"(inflated by {infl:.3g}) may still be too small; run longer"
        + (" or with more replicas" if replicas > 1 else ""))
    return BatchPlan(b, nb, adequate, infl, msg)
