"""Speed against accuracy of the grid solver, the DSMC and the Maxwellian closure (a script).

    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/speed_accuracy.py --mode small
    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/speed_accuracy.py --mode full

For every reference scene (``paper_default``; ``alpha02_mass50``: alpha = 0.2, m2/m1 = 50, the
paper's DSMC bath; ``spheres_3d``) it measures

* the grid solver (``kinetic.methods.grid.solve``) at each preset and along ladders of grid points
  (single grids and Richardson pairs), of quadrature sizes (every quadrature size scaled together
  on one grid) and of the steady-state tolerance;
* the DSMC (``dsmc_check.homogeneous.run``) along ladders of particle numbers and run lengths
  (several seeds: the error is the rms over seeds, the reported standard error their mean);
* the Maxwellian closure (a2 = 0: its error is |a2_ref|);

each point: wall time (median of ``--repeats`` runs after a warm-up run; compile time measured
separately in fresh subprocesses with an empty numba cache), peak memory of the run (tracemalloc,
one extra run: numpy buffers are traced), and the error against the reference (the grid solver's
finest setting, fine quadrature, points (96, 192) in full mode, (48, 96) in small mode) of
T_1/T_2, a2_i (max over species) and ln P(c) in the tail at c = 3 and 5 (P the speed pdf averaged
over [c - 0.1, c + 0.1], so that grid and DSMC are compared on the same bins).  The reference is
checked against a long DSMC run (printed, z-scores in DSMC standard errors).

Timings are per core: ``--threads`` (default 1) is written to NUMBA_NUM_THREADS before numba is
imported (the DSMC kernels are serial; this makes the ratio a like-for-like comparison).

Writes ``<out>/speed_accuracy_<mode>.csv`` and ``.nc`` (one row per configuration) and the log-log
figure ``<out>/speed_accuracy_<mode>.png`` (error against wall time, one curve per method: its
Pareto front), and prints the headline figures: time for the grid solver and for the DSMC to reach
a2 within 1e-3 and 1e-4 of the reference and their ratio (DSMC extrapolated with its
1/sqrt(time) law where its ladder does not reach the target: said so), and the grid solver's cost
exponents in grid points and in quadrature points (least-squares fit of log time against log size).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from datetime import datetime, timezone

TARGETS = (1e-3, 1e-4)
TAIL_POINTS = (3.0, 5.0)


# ---------------------------------------------------------------------------- configuration
def scenes(names):
    from kinetic.scene import load_scene

    out = []
    for name in names:
        if name == "alpha02_mass50":
            sc = load_scene("paper_default").with_fields({
                "collisions.restitution": 0.2, "species[1].mass": 25.0, "name": "alpha02_mass50"})
        else:
            sc = load_scene(name)
        out.append(sc)
    return out


def grid_ladders(mode, dim):
    """(ladder, label, solve kwargs) of the grid solver."""
    small = mode == "small"
    rows = [("preset", p, {"preset": p}) for p in ("quick", "draft", "standard", "fine")]
    singles = (12, 16, 24, 32) if small else (12, 16, 24, 32, 48, 64)
    for n in singles:
        rows.append(("points", f"N={n}", {"preset": "standard", "points": (n,),
                                          "sizing_points": min(16, n)}))
    pairs = ((12, 24), (16, 32)) if small else ((12, 24), (16, 32), (24, 48), (32, 64), (48, 96))
    for a, b in pairs:
        rows.append(("points", f"N={a},{b}", {"preset": "standard", "points": (a, b)}))
    quads = [(2, 6, 2, 4), (4, 12, 4, 6), (4, 12, 6, 8), (6, 24, 10, 12)]
    if not small:
        quads += [(8, 36, 14, 16)]
    if dim == 3 and small:
        quads = quads[:3]
    for pt, an, im, az in quads:
        rows.append(("quadrature", f"q={pt}x{an}x{im}" + (f"x{az}" if dim == 3 else ""),
                     {"preset": "standard", "points": (24,), "partner": pt, "angles": an,
                      "impact": im, "azimuths": az}))
    for tol in ((1e-6, 1e-8, 1e-12) if small else (1e-5, 1e-6, 1e-8, 1e-10, 1e-12)):
        rows.append(("tol", f"tol={tol:g}", {"preset": "standard", "tol": tol}))
    return rows


def dsmc_ladders(mode, dim):
    """(ladder, label, particles, time in tau_c)."""
    if mode == "small":
        parts = [(n, 300.0) for n in (2_000, 10_000, 40_000)]
        times = [(10_000, t) for t in (100.0, 1000.0)]
    else:
        parts = [(n, 1000.0) for n in (1_000, 3_000, 10_000, 30_000, 100_000)]
        times = [(10_000, t) for t in (100.0, 300.0, 3000.0, 10_000.0)]
    return ([("particles", f"N={n},t={t:g}", n, t) for n, t in parts]
            + [("time", f"N={n},t={t:g}", n, t) for n, t in times])


def reference_kwargs(mode):
    return {"preset": "fine", "points": (96, 192)} if mode == "full" else {"preset": "fine"}


# ---------------------------------------------------------------------------- observables
def tail_logp(ds, c):
    """ln of the speed pdf averaged over the two bins adjacent to c (per species)."""
    import numpy as np

    lo = ds["c_bin"].values - 0.05  # bin centres -> left edges (bins of 0.1)
    vals = []
    for k in range(ds.sizes["species"]):
        p = ds["speed_pdf"].values[k]
        sel = (lo >= c - 0.1 - 1e-9) & (lo < c + 0.1 - 1e-9)
        m = float(np.mean(p[sel]))
        vals.append(np.log(m) if m > 0 else np.nan)
    return np.array(vals)


def observables(ds):
    import numpy as np

    out = {"temperature_ratio": float(ds["temperature_ratio"]),
           "a2": np.asarray(ds["a2"].values, float)}
    for c in TAIL_POINTS:
        out[f"logp_c{c:g}"] = tail_logp(ds, c)
    return out


def errors(obs, ref):
    import numpy as np

    e = {"err_ratio": abs(obs["temperature_ratio"] - ref["temperature_ratio"]),
         "err_a2": float(np.max(np.abs(obs["a2"] - ref["a2"])))}
    for c in TAIL_POINTS:
        k = f"logp_c{c:g}"
        d = np.abs(obs[k] - ref[k])
        e[f"err_tail_c{c:g}"] = float(np.max(d)) if np.all(np.isfinite(d)) else float("nan")
    return e


# ---------------------------------------------------------------------------- measurement
def timed(fn, repeats, slow_s):
    """A first call under tracemalloc (peak memory; it also warms up), then ``repeats`` timed
    calls (one only when the first took longer than ``slow_s``)."""
    tracemalloc.start()
    t = time.perf_counter()
    first = fn()
    first_wall = time.perf_counter() - t
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    walls, results = [], []
    for _ in range(repeats if first_wall < slow_s else 1):
        t = time.perf_counter()
        results.append(fn())
        walls.append(time.perf_counter() - t)
    return first, results, walls, peak / 2 ** 20


def quad_size(res, dim):
    """Quadrature samples per node and partner panel: partner x angles x impact (x azimuths)."""
    return res["partner"] * res["angles"] * res["impact"] * (res["azimuths"] if dim == 3 else 1)


def run_grid(scene, kw, repeats, mode):
    from kinetic.errors import SolverError
    from kinetic.methods.grid import solve

    kw = dict(kw)
    preset = kw.pop("preset")
    try:
        first, results, walls, peak = timed(lambda: solve(scene, preset=preset, **kw), repeats,
                                             10.0 if mode == "small" else 60.0)
    except SolverError as exc:
        return None, {"status": -1, "message": str(exc)}
    ds = results[-1] if results else first
    st = json.loads(ds.attrs["solver_settings"])
    info = {"status": int(ds["status"]), "message": ds.attrs["message"],
            "wall": statistics.median(walls), "wall_min": min(walls), "runs": len(walls),
            "peak_mb": peak, "iterations": int(ds["iterations"]),
            "points": "x".join(str(p) for p in st["points"]), "n_fine": st["points"][-1],
            "quad_size": quad_size(st["resolution"], scene.dimension), "tol": st["tol"],
            "reported_a2_error": float(ds["a2_error"].max()),
            "energy_residual": float(abs(ds["energy_residual"]).max())}
    return ds, info


def run_dsmc(scene, particles, t_mft, repeats, seed0=1):
    from dsmc_check import homogeneous as H

    tau = scene.mean_free_time()
    seeds = iter(range(seed0, seed0 + 100))
    H.run(scene, particles=200, time=5 * tau, seed=0, progress=False)  # warm-up (compile/load)
    dss, walls = [], []
    for _ in range(repeats):
        t = time.perf_counter()
        dss.append(H.run(scene, particles=particles, time=t_mft * tau, seed=next(seeds),
                         progress=False))
        walls.append(time.perf_counter() - t)
    tracemalloc.start()
    H.run(scene, particles=particles, time=min(t_mft, 50.0) * tau, seed=999, progress=False)
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    return dss, {"wall": statistics.median(walls), "wall_min": min(walls), "runs": len(walls),
                 "peak_mb": peak, "particles": particles, "run_time_tau_c": t_mft}


def compile_times(threads):
    """First and second call of a tiny grid solve and a tiny DSMC run in fresh subprocesses,
    with an empty numba cache (compile) and with the warm shared cache (cache load)."""
    code = ("import time, json; t0 = time.perf_counter()\n"
            "from kinetic.scene import load_scene\nfrom kinetic.methods.grid import solve\n"
            "from dsmc_check import homogeneous as H\n"
            "s = load_scene('paper_default'); t1 = time.perf_counter()\n"
            "r = {'import': t1 - t0}\n"
            "for k in ('grid1', 'grid2'):\n"
            "    t = time.perf_counter(); solve(s, preset='draft'); r[k] = time.perf_counter() - t\n"
            "for k in ('dsmc1', 'dsmc2'):\n"
            "    t = time.perf_counter(); H.run(s, particles=500, time=10 * s.mean_free_time(), "
            "progress=False); r[k] = time.perf_counter() - t\n"
            "print(json.dumps(r))\n")
    out = {}
    with tempfile.TemporaryDirectory() as cold:
        for label, cache in (("cold cache", cold),
                             ("warm cache", os.environ.get("NUMBA_CACHE_DIR", "/tmp/numba_cache"))):
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_NUM_THREADS=str(threads))
            p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                               text=True)
            if p.returncode != 0:
                out[label] = {"error": p.stderr.strip().splitlines()[-1:]}
                continue
            out[label] = json.loads(p.stdout.strip().splitlines()[-1])
    return out


# ---------------------------------------------------------------------------- analysis
def pareto(points):
    """Pareto front (increasing time, strictly decreasing error) of (time, error) pairs."""
    import math

    best, front = math.inf, []
    for t, e in sorted(p for p in points if p[1] == p[1] and p[1] > 0):
        if e < best:
            front.append((t, e))
            best = e
    return front


def time_to_reach(rows, method, key, eps):
    ok = [r["wall"] for r in rows if r["method"] == method and r.get(key, float("nan")) <= eps
          and r.get("status", 0) == 0]
    return min(ok) if ok else None


def dsmc_law(rows, scene):
    """C in  a2 standard error = C / sqrt(wall): median over the DSMC ladder."""
    import numpy as np

    cs = [r["stderr_a2"] * np.sqrt(r["wall"]) for r in rows
          if r["method"] == "dsmc" and r["scene"] == scene and r["stderr_a2"] > 0]
    return float(np.median(cs)) if cs else float("nan")


def fit_exponent(xs, ys):
    import numpy as np

    xs, ys = np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float))
    if xs.size < 2:
        return float("nan")
    return float(np.polyfit(xs, ys, 1)[0])


def figure(rows, names, path, mode, stamp):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [("err_a2", "max |a2 - a2_ref|"), ("err_ratio", "|T1/T2 - ref|"),
            ("err_tail_c3", "|ln P(3) - ref|")]
    styles = {"grid": ("C0", "o"), "dsmc": ("C3", "s"), "closure": ("k", "*")}
    fig, axes = plt.subplots(len(keys), len(names), figsize=(4.2 * len(names), 3.3 * len(keys)),
                             squeeze=False)
    for j, name in enumerate(names):
        for i, (key, lab) in enumerate(keys):
            ax = axes[i][j]
            for method, (col, mk) in styles.items():
                pts = [(r["wall"], r.get(key, float("nan"))) for r in rows
                       if r["scene"] == name and r["method"] == method and r.get("status", 0) >= 0]
                pts = [p for p in pts if p[1] == p[1] and p[1] > 0]
                if not pts:
                    continue
                ax.scatter(*zip(*pts), color=col, marker=mk, s=14, alpha=0.45)
                fr = pareto(pts)
                ax.plot(*zip(*fr), color=col, marker=mk, ms=4, label=method)
            if key == "err_a2":
                for eps in TARGETS:
                    ax.axhline(eps, color="0.7", lw=0.8, ls=":")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("wall time per run [s] (one core)")
            ax.set_ylabel(lab)
            if i == 0:
                ax.set_title(name)
            ax.legend(fontsize=7)
    fig.suptitle(f"speed against accuracy ({mode} mode, {stamp})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mode", choices=("small", "full"), default="small")
    ap.add_argument("--out", default="notebooks/figures")
    ap.add_argument("--scenes", default=None, help="comma-separated (default: small: "
                    "paper_default; full: paper_default,alpha02_mass50,spheres_3d)")
    ap.add_argument("--threads", type=int, default=1, help="NUMBA_NUM_THREADS (default 1)")
    ap.add_argument("--repeats", type=int, default=None, help="timed runs per point "
                    "(default small 2, full 3)")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time subprocesses")
    args = ap.parse_args(argv)
    os.environ["NUMBA_NUM_THREADS"] = str(args.threads)
    os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/numba_cache")

    import numpy as np
    import pandas as pd
    import resource

    mode = args.mode
    names = (args.scenes.split(",") if args.scenes else
             ["paper_default"] if mode == "small" else
             ["paper_default", "alpha02_mass50", "spheres_3d"])
    repeats = args.repeats or (2 if mode == "small" else 3)
    os.makedirs(args.out, exist_ok=True)
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    machine = f"{platform.node()} {platform.processor() or platform.machine()}, " \
              f"{os.cpu_count()} cores, threads {args.threads}"
    t_all = time.perf_counter()
    print(f"speed_accuracy {mode} mode, {stamp}, {machine}, load {os.getloadavg()[0]:.2f}",
          flush=True)

    comp = {} if args.no_compile else compile_times(args.threads)
    for label, r in comp.items():
        if "error" in r:
            print(f"compile ({label}): failed {r['error']}")
            continue
        print(f"compile ({label}): import {r['import']:.1f} s; grid draft first call "
              f"{r['grid1']:.1f} s, second {r['grid2']:.2f} s -> compile/load "
              f"{r['grid1'] - r['grid2']:.1f} s; DSMC first {r['dsmc1']:.1f} s, second "
              f"{r['dsmc2']:.2f} s -> {r['dsmc1'] - r['dsmc2']:.1f} s", flush=True)

    rows = []
    from kinetic.closure import closure_temperatures
    from kinetic.methods.grid import solve

    for scene in scenes(names):
        name = scene.name
        print(f"\n=== scene {name} (d = {scene.dimension}, alpha = "
              f"{scene.restitution[0, 0]:g}, m = {scene.masses.tolist()})", flush=True)
        # reference
        rk = reference_kwargs(mode)
        t = time.perf_counter()
        ref_ds = solve(scene, **rk)
        ref_wall = time.perf_counter() - t
        ref = observables(ref_ds)
        print(f"reference: grid {rk}, {ref_wall:.1f} s, status {int(ref_ds.status)}, T1/T2 = "
              f"{ref['temperature_ratio']:.8f} +- {float(ref_ds.temperature_ratio_error):.1e}, "
              f"a2 = {np.round(ref['a2'], 7).tolist()} +- "
              f"{float(ref_ds.a2_error.max()):.1e}", flush=True)
        # grid ladders
        for ladder, label, kw in grid_ladders(mode, scene.dimension):
            ds, info = run_grid(scene, kw, repeats, mode)
            row = {"scene": name, "method": "grid", "ladder": ladder, "label": label, **info}
            if ds is not None:
                row.update(errors(observables(ds), ref))
            rows.append(row)
            print(f"  grid {ladder:<10} {label:<18} wall {row.get('wall', float('nan')):7.3f} s  "
                  f"mem {row.get('peak_mb', float('nan')):7.1f} MB  err a2 "
                  f"{row.get('err_a2', float('nan')):.1e} T1/T2 "
                  f"{row.get('err_ratio', float('nan')):.1e} lnP(3) "
                  f"{row.get('err_tail_c3', float('nan')):.1e} lnP(5) "
                  f"{row.get('err_tail_c5', float('nan')):.1e}  status {row['status']}",
                  flush=True)
        # closure
        walls = []
        for _ in range(5):
            t = time.perf_counter()
            cl = closure_temperatures(scene)
            walls.append(time.perf_counter() - t)
        rows.append({"scene": name, "method": "closure", "ladder": "closure", "label": "closure",
                     "wall": statistics.median(walls), "runs": 5, "status": 0,
                     "err_ratio": abs(float(cl.temperature_ratio) - ref["temperature_ratio"]),
                     "err_a2": float(np.max(np.abs(ref["a2"])))})
        print(f"  closure wall {rows[-1]['wall']:.4f} s err a2 {rows[-1]['err_a2']:.1e} "
              f"T1/T2 {rows[-1]['err_ratio']:.1e}", flush=True)
        # DSMC ladders
        for ladder, label, n, tm in dsmc_ladders(mode, scene.dimension):
            dss, info = run_dsmc(scene, n, tm, repeats)
            errs = [errors(observables(d), ref) for d in dss]
            row = {"scene": name, "method": "dsmc", "ladder": ladder, "label": label, **info,
                   "status": max(int(d.status) for d in dss),
                   "stderr_a2": float(np.mean([float(d.a2_stderr.max()) for d in dss])),
                   "stderr_ratio": float(np.mean([float(d.temperature_ratio_stderr)
                                                  for d in dss]))}
            for k in errs[0]:
                v = np.array([e[k] for e in errs])
                row[k] = float(np.sqrt(np.mean(v ** 2)))
            rows.append(row)
            print(f"  dsmc {ladder:<10} {label:<18} wall {info['wall']:7.2f} s  mem "
                  f"{info['peak_mb']:7.1f} MB  err a2 {row['err_a2']:.1e} (stderr "
                  f"{row['stderr_a2']:.1e}) T1/T2 {row['err_ratio']:.1e} (stderr "
                  f"{row['stderr_ratio']:.1e}) lnP(3) {row['err_tail_c3']:.1e} lnP(5) "
                  f"{row['err_tail_c5']:.1e}", flush=True)
        # long DSMC check of the reference
        n_long, t_long = (50_000, 2000.0) if mode == "small" else (100_000, 10_000.0)
        t = time.perf_counter()
        from dsmc_check import homogeneous as H
        long = H.run(scene, particles=n_long, time=t_long * scene.mean_free_time(), seed=7,
                     progress=False)
        lw = time.perf_counter() - t
        lo = observables(long)
        z_r = (lo["temperature_ratio"] - ref["temperature_ratio"]) / float(
            long.temperature_ratio_stderr)
        z_a = (lo["a2"] - ref["a2"]) / long.a2_stderr.values
        print(f"  reference check, long DSMC (N = {n_long}, {t_long:g} tau_c, {lw:.0f} s, status "
              f"{int(long.status)}): T1/T2 = {lo['temperature_ratio']:.5f} +- "
              f"{float(long.temperature_ratio_stderr):.1e} (grid {ref['temperature_ratio']:.5f},"
              f" z = {z_r:+.1f}); a2 = {np.round(lo['a2'], 5).tolist()} +- "
              f"{np.round(long.a2_stderr.values, 5).tolist()} (grid "
              f"{np.round(ref['a2'], 5).tolist()}, z = {np.round(z_a, 1).tolist()}); ln P(3) "
              f"{np.round(lo['logp_c3'], 3).tolist()} vs grid "
              f"{np.round(ref['logp_c3'], 3).tolist()}", flush=True)
        rows.append({"scene": name, "method": "reference", "ladder": "reference",
                     "label": json.dumps(rk), "wall": ref_wall, "status": int(ref_ds.status),
                     "err_a2": float(ref_ds.a2_error.max()),
                     "err_ratio": float(ref_ds.temperature_ratio_error),
                     "dsmc_check_z_ratio": z_r, "dsmc_check_z_a2": float(np.max(np.abs(z_a)))})

    # ---------------------------------------------------------------- tables and figure
    df = pd.DataFrame(rows)
    base = os.path.join(args.out, f"speed_accuracy_{mode}")
    df.to_csv(base + ".csv", index=False)
    ds = df.to_xarray().rename({"index": "row"})
    for v in ds.data_vars:
        if ds[v].dtype == object:
            ds[v] = ds[v].astype(str)
    ds.attrs.update({"created": stamp, "machine": machine, "mode": mode,
                     "compile": json.dumps(comp)})
    ds.to_netcdf(base + ".nc")
    figure(rows, names, base + ".png", mode, stamp)
    print(f"\nwrote {base}.csv, {base}.nc, {base}.png")

    print("\n=== headline (one core per method, same run)")
    print(f"{'scene':<16} {'target':>7} {'grid s':>9} {'DSMC s':>10} {'ratio':>9}  DSMC basis")
    for name in names:
        C = dsmc_law(rows, name)
        dmax = max(r["wall"] for r in rows if r["method"] == "dsmc" and r["scene"] == name)
        for eps in TARGETS:
            tg = min([r["wall"] for r in rows if r["scene"] == name and r["method"] == "grid"
                      and r.get("err_a2", np.inf) <= eps and r["status"] == 0] or [np.nan])
            meas = [r["wall"] for r in rows if r["scene"] == name and r["method"] == "dsmc"
                    and r["err_a2"] <= eps and r["stderr_a2"] <= eps]
            t_law = (C / eps) ** 2
            if meas:
                td, basis = min(meas), f"measured (law C/sqrt(t): {t_law:.3g} s)"
            else:
                td, basis = t_law, (f"extrapolated with stderr = {C:.2g}/sqrt(t) (longest run "
                                    f"{dmax:.0f} s did not reach it)")
            print(f"{name:<16} {eps:>7.0e} {tg:>9.3g} {td:>10.3g} {td / tg:>9.3g}  {basis}")
    print("\n=== grid cost exponents (fit of log wall time against log size)")
    for name in names:
        pts = [r for r in rows if r["scene"] == name and r["method"] == "grid"
               and r["ladder"] == "points" and "," not in r["label"] and "wall" in r]
        qs = [r for r in rows if r["scene"] == name and r["method"] == "grid"
              and r["ladder"] == "quadrature" and "wall" in r]
        ep = fit_exponent([r["n_fine"] for r in pts], [r["wall"] for r in pts])
        epi = fit_exponent([r["n_fine"] for r in pts], [r["wall"] / r["iterations"] for r in pts])
        eq = fit_exponent([r["quad_size"] for r in qs], [r["wall"] for r in qs])
        eqi = fit_exponent([r["quad_size"] for r in qs], [r["wall"] / r["iterations"] for r in qs])
        print(f"{name:<16} grid points N: time ~ N^{ep:.2f} (per operator evaluation N^{epi:.2f},"
              f" N = {[r['n_fine'] for r in pts]}); quadrature size Q: time ~ Q^{eq:.2f} (per "
              f"evaluation Q^{eqi:.2f}, Q = {[r['quad_size'] for r in qs]})")
    print("\n=== presets (median wall, error against the reference)")
    print(f"{'scene':<16} {'preset':<9} {'wall s':>8} {'mem MB':>7} {'err T1/T2':>10} "
          f"{'err a2':>9} {'err lnP3':>9} {'err lnP5':>9} {'reported a2 err':>15}")
    for r in rows:
        if r["method"] == "grid" and r["ladder"] == "preset":
            print(f"{r['scene']:<16} {r['label']:<9} {r['wall']:>8.3f} {r['peak_mb']:>7.1f} "
                  f"{r['err_ratio']:>10.1e} {r['err_a2']:>9.1e} {r['err_tail_c3']:>9.1e} "
                  f"{r['err_tail_c5']:>9.1e} {r['reported_a2_error']:>15.1e}")
    ru = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"\npeak RSS of this process {ru:.0f} MB; total {time.perf_counter() - t_all:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
