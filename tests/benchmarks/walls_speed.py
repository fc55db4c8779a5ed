"""Speed of the walled box: particle-steps per second with walls and gravity next to the periodic
box, and the wall-clock time to the paper's profiles with errors below 2 % in the bulk.

1. Flight alone (the stream functions): walls.stream_walls (thermal and harmonic bottom wall,
   gravity) against flight.stream_periodic (no bath), N = 1e3 .. 1e5 uniformly spread particles,
   median of repeated calls.
2. Whole engine steps (flight + sort + hard-sphere collisions): the paper's thermal-wall scene
   against a periodic box with the same particles, masses, restitution and mean density.
3. Time to 2 %: from a run of the thermal-wall scene, the largest relative batch-means error of
   T_i(y) over the bulk bins (1 <= y < 8), extrapolated as err^2 ~ 1/time.

    python tests/benchmarks/walls_speed.py [--quick] [--two-percent-time 1500]
        [--only-two-percent]

CPU timings on the machine it runs on (the development machine is a shared 2-core box: compare
ratios measured in one run, not absolute numbers across runs).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")

from kinetic.scene import Scene, load_scene  # noqa: E402
from dsmc_check.spatial import walls as W  # noqa: E402
from dsmc_check.spatial.flight import stream_periodic  # noqa: E402
from dsmc_check.spatial import walled_driver as WD  # noqa: E402


def _median_time(f, reps):
    ts = []
    for k in range(reps):
        t = time.perf_counter()
        f(k)
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def flight_table(sizes):
    print("## Flight only (particle-flights per second, median)")
    print("| N | periodic (free) | walls thermal + g | walls harmonic + g | thermal/periodic |")
    print("|---|---|---|---|---|")
    for n in sizes:
        rng = np.random.default_rng(0)
        x = np.column_stack([rng.uniform(0, 14, n), rng.uniform(2.0, 14, n)])
        v = rng.normal(0, 2, (n, 2))
        sp = (np.arange(n) % 2).astype(np.int64)
        spp = np.zeros((2, 4))
        spp[:, 0] = [0.5, 2.0]
        box = np.array([14.142, 14.142])
        acc = np.zeros((2, 4))
        rates = []
        for f, wp in ((stream_periodic, np.zeros(1)), (W.stream_walls, W.wall_params(0, 1.0, 20.0)),
                      (W.stream_walls, W.wall_params(2, 1.0, 0.0, 1.0, 3.0, 0.9))):
            xx, vv = x.copy(), v.copy()
            f(xx, vv, sp, 0.01, 0.0, box, spp, wp, np.uint64(1), acc)
            reps = max(5, int(3e6 // n))
            dt = _median_time(lambda k: f(xx, vv, sp, 0.01, 0.01 * k, box, spp, wp,
                                          np.uint64(k), acc), reps)
            rates.append(n / dt)
        print(f"| {n} | {rates[0]:.3g} | {rates[1]:.3g} | {rates[2]:.3g} | "
              f"{rates[1] / rates[0]:.2f} |")


def _periodic_twin(scene):
    d = scene.to_dict()
    d["space"] = {"box": list(scene.space.box), "boundaries": "periodic"}
    d["name"] = scene.name + "_periodic"
    return Scene.from_dict(d)


def engine_table(particles, steps):
    print("\n## Engine steps (flight + sort + hard-sphere collisions), dt = 0.01")
    print("| scene | N simulated | particle-steps/s | collisions per step |")
    print("|---|---|---|---|")
    walled = load_scene("paper_wall_thermal")
    for sc, label in ((walled, "walls + gravity, thermal T_w = 20"),
                      (_periodic_twin(walled), "periodic box, same particles, no bath")):
        st = WD._settings(walled, dict(particles=particles, dt=0.01))
        if sc is walled:
            eng, *_ = WD._build(sc, st)
        else:
            # the same engine, periodic mode and the same cells, started from the walled state
            from dsmc_check.spatial.engine import Engine
            e0, *_ = WD._build(walled, st)
            x = e0.x.copy()
            x[:, 1] = np.random.default_rng(1).uniform(0, sc.space.box[1], x.shape[0])
            eng = Engine(x, e0.v, e0.sp, e0.box, e0.masses, e0.alpha, e0.spp, e0.dt, e0.nc,
                         mode="periodic", rule="hard_sphere", kmat=e0.kmat)
        keys = np.arange(1, 2 * (steps + 200) + 10, dtype=np.uint64)
        eng.advance(200, keys)              # settle (walled: the floor layer forms)
        eng.reset_accumulators()
        t = time.perf_counter()
        eng.advance(steps, keys[400:])
        wall = time.perf_counter() - t
        n = eng.x.shape[0]
        print(f"| {label} | {n} | {n * steps / wall:.3g} | {eng.n_coll.sum() / steps:.0f} |")


def time_to_two_percent(quick, run_time=None):
    sc = load_scene("paper_wall_thermal")
    kw = dict(particles=2000, time=run_time or (40.0 if quick else 120.0), burn_in=40.0,
              dt=0.02, bins=16, bin_ratio=6.0)
    t = time.perf_counter()
    res = WD.run_walled(sc, **kw)
    wall = time.perf_counter() - t
    pr = res["profiles"]
    c = pr["centres"]
    bulk = (c >= 1.0) & (c < 8.0)
    rel = pr["temperature_err"][:, bulk] / pr["temperature"][:, bulk]
    worst = float(np.nanmax(rel))
    sampling = res["wall_time"] - res["burn_wall_time"]
    need = sampling * (worst / 0.02) ** 2
    print("\n## Time to the paper's profiles with errors below 2 % in the bulk (1 <= y < 8)")
    print(f"run: {int(res['n_sim'].sum())} simulated particles, {kw['time']} time units sampled, "
          f"wall-clock {wall:.0f} s (sampling {sampling:.0f} s); largest relative error of "
          f"T_i(y) in the bulk {100 * worst:.1f} % (density: "
          f"{100 * np.nanmax(pr['density_err'][:, bulk] / pr['density'][:, bulk]):.1f} %, "
          f"T_1/T_2: {100 * np.nanmax(pr['ratio_err'][bulk] / pr['ratio'][bulk]):.1f} %); "
          f"batches adequate: {res['batches_adequate']}")
    print(f"extrapolated sampling wall-clock for 2 %: {need:.0f} s "
          f"({kw['time'] * (worst / 0.02) ** 2:.0f} time units) plus the burn-in")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--two-percent-time", type=float, default=None,
                    help="sampled time of the run of part 3 (default 120; 1500 reaches 2 %% "
                         "on T_1/T_2)")
    ap.add_argument("--only-two-percent", action="store_true")
    a = ap.parse_args(argv)
    if not a.only_two_percent:
        flight_table([1000, 10000] if a.quick else [1000, 10000, 100000])
        engine_table(2000 if a.quick else 4000, 200 if a.quick else 1000)
    time_to_two_percent(a.quick, a.two_percent_time)


if __name__ == "__main__":
    main()
