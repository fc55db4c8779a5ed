"""Independent DSMC replicas in threads, combined into one estimate (issue 17)."""
from __future__ import annotations

import numpy as np
import pytest

from dsmc_check import analysis as A
from dsmc_check import homogeneous as H
from dsmc_check import replicas as R
from kinetic import dataset as kd
from kinetic.scene import load_scene


def test_replica_count_is_checked():
    assert R.check_replicas(0) == R.cpu_count()
    assert R.check_replicas(2) == 2
    for bad in (-1, 10_000, "x"):
        with pytest.raises(ValueError, match="replicas"):
            R.check_replicas(bad)


def test_two_replicas_in_threads_are_combined():
    """Two threads, own seeds: per-replica temperatures differ, the combined value is their
    pooled mean, the combined error is smaller than either replica's, elastic T = T_b holds."""
    scene = load_scene("elastic_mass10")
    ds = H.run(scene, particles=1000, time=60.0, seed=3, progress=False, replicas=2)
    assert ds.attrs["replicas"] == 2
    tr = ds["temperature_replica"].values
    assert tr.shape == (2, 2) and not np.allclose(tr[0], tr[1])
    t, se = ds["temperature"].values, ds["temperature_stderr"].values
    assert np.all(np.abs(t - tr.mean(axis=0)) < 0.2 * se + 1e-12)  # equal used lengths
    assert np.all(np.abs(t - 1.0) < 5 * se), (t, se)
    one = H.run(scene, particles=1000, time=60.0, seed=3, progress=False)
    assert np.all(ds["temperature_stderr"].values < one["temperature_stderr"].values * 1.05)


def test_threaded_replicas_equal_the_same_seeds_run_one_after_the_other():
    """Threads share nothing that a replica's numbers depend on: each thread's records are
    bit-identical to a serial run with the same child seed (a shared random state, a shared
    accumulator or a race in the kernels would break this)."""
    from dsmc_check.sampling import initial_temperatures, simulate

    scene = load_scene("paper_default")
    system = H.system_from_scene(scene, 600)
    t0 = initial_temperatures(scene)
    recs = R.run_replicas(system, 8.0, 0.5, 11, t0, 2, False)
    kids = np.random.SeedSequence(11).spawn(2)
    for r in range(2):
        ref = simulate(system, 8.0, 0.5, kids[r], t0)
        for key in ("moments", "e_coll", "e_bath", "n_coll", "velocities"):
            assert np.array_equal(recs[r][key], ref[key]), (r, key)
    assert not np.array_equal(recs[0]["moments"], recs[1]["moments"])


def test_stop_flag_ends_every_replica_at_a_sampling_time():
    import threading

    from dsmc_check.sampling import initial_temperatures, simulate

    scene = load_scene("paper_default")
    system = H.system_from_scene(scene, 400)
    stop = threading.Event()
    stop.set()
    rec = simulate(system, 50.0, 0.5, 1, initial_temperatures(scene), stop=stop)
    assert rec["interrupted"] and rec["n_done"] == 0


def test_replicas_that_disagree_are_flagged_and_inflated():
    scene = load_scene("elastic_mass10")
    system = H.system_from_scene(scene, 1000)
    dt = 0.4
    recs = [H.simulate(system, 120.0, dt, s, np.ones(2)) for s in (1, 2, 3)]
    cfg = dict(particles=1000, time=120.0, seed=1, sample_interval=dt, burn_in=0.0, tau_c=0.4)
    ok = A.dataset(scene, system, recs, cfg, 1.0, kd)
    recs[2]["moments"][:, 0, :] *= np.array([1.05, 1.05 ** 2, 1.05 ** 3])  # a 5 % hotter copy
    bad = A.dataset(scene, system, recs, cfg, 1.0, kd)
    assert "scatter more than their error bars" in bad.attrs["message"]
    assert int(bad["status"]) == kd.STATUS_NOT_CONVERGED
    assert bad["temperature_stderr"].values[0] > 2 * ok["temperature_stderr"].values[0]


def test_combined_estimate_pools_the_replicas():
    """In-process: three records combined are the pooled mean of their used samples, with a
    smaller error than a typical (rms) replica's."""
    scene = load_scene("elastic_mass10")
    system = H.system_from_scene(scene, 800)
    dt = 0.4
    recs = [H.simulate(system, 80.0, dt, s, np.ones(2)) for s in (4, 5, 6)]
    cfg = dict(particles=800, time=80.0, seed=4, sample_interval=dt, burn_in=0.0, tau_c=0.4)
    three = A.dataset(scene, system, recs, cfg, 1.0, kd)
    ones = [A.dataset(scene, system, [r], cfg, 1.0, kd)["temperature_stderr"].values
            for r in recs]
    parts = [A._equilibrate(system, r, cfg) for r in recs]
    m2 = sum(r["moments"][k0:, :, 0].sum(axis=0) for r, (k0, _, _) in zip(recs, parts))
    n = sum(r["n_done"] - k0 for r, (k0, _, _) in zip(recs, parts))
    want = system.masses * m2 / n / 2
    assert np.allclose(three["temperature"].values, want, rtol=1e-12)
    rms = np.sqrt(np.mean(np.square(ones), axis=0))
    assert np.all(three["temperature_stderr"].values < rms), (three["temperature_stderr"], rms)
    assert three.attrs["replicas"] == 3 and three["temperature_replica"].shape == (3, 2)
