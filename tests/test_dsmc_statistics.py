"""Batch-means error bars of the DSMC (issue 12): enough batches of enough autocorrelation
times, short-series corrections, and a check of the estimator against pymbar's statistical
inefficiency (optional: skipped where pymbar is not installed)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from dsmc_check import statistics as st


def _ar1(n, rho, rng, k=1):
    x = np.empty((k, n))
    x[:, 0] = rng.standard_normal(k) / math.sqrt(1 - rho * rho)
    e = rng.standard_normal((k, n))
    for i in range(1, n):
        x[:, i] = rho * x[:, i - 1] + e[:, i]
    return x


def test_short_runs_get_at_least_8_batches_and_are_flagged():
    """The issue's case: 186 samples with tau_int ~ 3.3 gave 16 batches of 3.3 tau_int and
    an error 2x too small; now 8 batches of 7 tau_int, the bias factor, and status 1."""
    plan = st.batch_plan(186, 3.3)
    assert plan.batches == 8 and plan.length >= 7 * 3.3 - 1
    assert not plan.adequate and "100 needed" in plan.message
    assert plan.inflation > 1.0
    long = st.batch_plan(20000, 3.3)
    assert long.adequate and long.length == 33 and long.batches >= 16
    assert abs(long.inflation - 1 / math.sqrt(1 - 0.1)) < 1e-12


def test_bias_correction_of_tau_from_short_series():
    """AR(1) with rho = 0.8 (tau_int = (1+rho)/(2(1-rho)) = 4.5): Sokal's estimate is low on
    average from short series (3.9 from 150 samples, 4.1 from 400); the corrected estimate is
    closer at 400 samples and errs on the high (conservative) side at 150."""
    rng = np.random.default_rng(5)
    for n in (150, 400):
        xs = _ar1(n, 0.8, rng, k=200)
        raw = np.mean([st.integrated_autocorrelation_time(x) for x in xs])
        cor = np.mean([st.integrated_autocorrelation_time(x, bias_correct=True) for x in xs])
        assert raw < 4.5 * 0.95 and cor > 4.5 * 0.97, (n, raw, cor)
        if n == 400:
            assert abs(cor - 4.5) < abs(raw - 4.5), (raw, cor)


def test_batch_means_cover_the_seed_scatter_of_short_ar1_runs():
    """Two time scales (like the heavy species: a fast exchange mode and a slow bath mode),
    200 samples per run: the scatter of the run means over 400 runs against the rms of the
    reported errors (batch plan + corrections) stays within 1.25 (it was 1.6 with 16 batches
    and the raw tau)."""
    rng = np.random.default_rng(11)
    k, n = 400, 200
    x = _ar1(n, 0.6, rng, k) + _ar1(n, 0.92, rng, k) * 0.35
    means, errs = [], []
    for s in x:
        tau = st.integrated_autocorrelation_time(s, bias_correct=True)
        plan = st.batch_plan(n, tau)
        b = st.batch_values(s, plan.length, plan.batches)
        means.append(s.mean())
        errs.append(b.std(ddof=1) / math.sqrt(plan.batches) * plan.inflation)
    ratio = np.std(means, ddof=1) / math.sqrt(np.mean(np.square(errs)))
    assert ratio < 1.25, ratio


def test_autocorrelation_time_agrees_with_pymbar():
    """pymbar.timeseries.statistical_inefficiency g = 1 + 2 sum (1 - k/n) rho(k) (truncated at
    the first negative rho) is 2 tau_int: on a long AR(1) both agree with the exact 4.5 within
    10 %.  (pymbar is not used at run time: same answer, a heavy import with console banners,
    and no short-series correction.)"""
    ts = pytest.importorskip("pymbar.timeseries")
    import warnings
    rng = np.random.default_rng(2)
    x = _ar1(40000, 0.8, rng)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = ts.statistical_inefficiency(x)
    ours = st.integrated_autocorrelation_time(x)
    assert abs(g / 2 - 4.5) < 0.45 and abs(ours - 4.5) < 0.45
    assert abs(ours - g / 2) < 0.1 * ours


@pytest.mark.slow
def test_dsmc_seed_scatter_of_the_slow_heavy_species_matches_the_error():
    """The issue's case: elastic masses 1 and 10, recipe 2, beta = 0.1, 20000 particles, time
    150: the scatter of T_i over 16 seeds against the rms reported error, pooled over both
    species, below 1.5 (was 1.7 and 2.0 for 8 seeds)."""
    from dsmc_check.homogeneous import run
    from kinetic.scene import load_scene

    scene = load_scene("elastic_mass10")
    t, e = [], []
    for seed in range(16):
        ds = run(scene, particles=20000, time=150.0, seed=seed, progress=False)
        t.append(ds["temperature"].values)
        e.append(ds["temperature_stderr"].values)
        assert int(ds["status"]) == 1  # too short to be trusted: flagged
    t, e = np.array(t), np.array(e)
    ratio = np.sqrt(np.mean(t.var(axis=0, ddof=1)) / np.mean(e ** 2))
    assert ratio < 1.5, ratio
