"""The paper's Sec. IV findings as measured tables (walled box under gravity, walled_driver).

1. Thermal wall (paper_wall_thermal, Figs. 10, 12): T_1(y)/T_2(y) against height, n_i(y), T_i(y),
   with batch-means errors, for the hard_sphere rule and the paper's fixed_rate rule.
2. Harmonic wall (paper_wall_harmonic_w*, Fig. 11): height of the density maximum and centre of
   mass against omega (A = 1, alpha = alpha_w = 0.9).
3. Feitosa-Menon comparison (paper_wall_feitosa_menon): T_1/T_2 (density-weighted over heights and
   in the bulk) for both rules, beside the paper's 0.75 and the experiment's 0.66 +- 0.06.

The fixed_rate rule needs tau_c, which Sec. IV does not give: tau_c = 0.16 of Sec. III B is used
(stated in the output), r_B = 2 mean spacings (driver default).

    python tests/benchmarks/walls_paper.py [--quick] [--part thermal|omega|fm|all]
        [--omega-rule hard_sphere|fixed_rate]

Timings depend on the machine (the development machine is a shared 2-core box).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time


os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")

from kinetic.scene import Scene, load_scene  # noqa: E402
from dsmc_check.spatial import profiles as P  # noqa: E402
from dsmc_check.spatial.walled_driver import run_walled  # noqa: E402

TAU_C_FIXED_RATE = 0.16


def with_rule(scene, rule):
    if rule == "hard_sphere":
        return scene
    d = scene.to_dict()
    d["collisions"].update(rule="fixed_rate", collision_time=TAU_C_FIXED_RATE)
    return Scene.from_dict(d, name=scene.name + "_fixed_rate")


def weighted_ratio(res, y_lo=0.0, y_hi=math.inf):
    """Density-weighted T_1/T_2 over the heights in [y_lo, y_hi) and its batch error:
    ratio of the pooled kinetic temperatures of the two species there."""
    sums = res["sums"].sum(axis=1)                       # (B, S, nb, K)
    c = 0.5 * (res["edges"][1:] + res["edges"][:-1])
    sel = (c >= y_lo) & (c < y_hi)
    sb = sums[:, :, sel, :].sum(axis=2)                  # (B, S, K) pooled over the heights
    from dsmc_check.spatial.profiles import _moments_to_profiles
    m = res_masses(res)
    per = _moments_to_profiles(sb[:, :, None, :], 2, m)["temperature"][..., 0]   # (B, S)
    tot = _moments_to_profiles(sb.sum(axis=0)[:, None, :], 2, m)["temperature"][:, 0]
    r = per[:, 0] / per[:, 1]
    return tot[0] / tot[1], r.std(ddof=1) / math.sqrt(r.size)


def res_masses(res):
    return res["_masses"]


def run(scene, **kw):
    t = time.perf_counter()
    res = run_walled(scene, **kw)
    res["_masses"] = scene.masses
    res["_wall"] = time.perf_counter() - t
    return res


def thermal_table(quick):
    kw = dict(particles=1000 if quick else 2000, time=60.0 if quick else 240.0,
              burn_in=30.0 if quick else 60.0, dt=0.02, bins=16, bin_ratio=6.0)
    out = {}
    for rule in ("hard_sphere", "fixed_rate"):
        sc = with_rule(load_scene("paper_wall_thermal"), rule)
        res = run(sc, **kw)
        out[rule] = res
        pr = res["profiles"]
        print(f"\n## Thermal wall T_w = 20, alpha = 0.6, m = 0.5 / 2, rule {rule}"
              f"{' (tau_c = 0.16)' if rule == 'fixed_rate' else ''}: "
              f"{int(res['n_sim'].sum())} simulated particles, dt = {kw['dt']}, "
              f"time {kw['time']} after {kw['burn_in']}, wall-clock {res['_wall']:.0f} s")
        print("| y | n_1 | n_2 | T_1 | T_2 | T_1/T_2 |")
        print("|---|---|---|---|---|---|")
        for k, y in enumerate(pr["centres"]):
            print(f"| {y:.2f} | {pr['density'][0, k]:.3f} +- {pr['density_err'][0, k]:.3f} "
                  f"| {pr['density'][1, k]:.3f} +- {pr['density_err'][1, k]:.3f} "
                  f"| {pr['temperature'][0, k]:.3f} +- {pr['temperature_err'][0, k]:.3f} "
                  f"| {pr['temperature'][1, k]:.3f} +- {pr['temperature_err'][1, k]:.3f} "
                  f"| {pr['ratio'][k]:.3f} +- {pr['ratio_err'][k]:.3f} |")
        r, e = weighted_ratio(res)
        pw = res["wall_power"].sum(axis=1)
        ds = res["dissipation"].sum(axis=1)
        nb = pw.size
        area_frac = pr["density"].sum(axis=0).max() * math.pi / 4
        print(f"pooled T_1/T_2 = {r:.3f} +- {e:.3f}; wall power {pw.mean():.2f} +- "
              f"{pw.std(ddof=1) / math.sqrt(nb):.2f}, dissipation {ds.mean():.2f} +- "
              f"{ds.std(ddof=1) / math.sqrt(nb):.2f}; peak area fraction n pi sigma^2/4 = "
              f"{area_frac:.2f}; centre of mass {res['com'].mean(axis=0).round(3)}; "
              f"density maximum at y = "
              f"{[round(P.density_peak(pr['centres'], pr['density'][i]), 3) for i in (0, 1)]}")
    return out


def omega_table(quick, rule="hard_sphere"):
    kw = dict(particles=1000 if quick else 2000, time=50.0 if quick else 160.0,
              burn_in=30.0 if quick else 50.0, dt=0.01, bins=24, bin_ratio=3.0)
    print(f"\n## Harmonic wall A = 1, alpha = alpha_w = 0.9, {rule}: density maximum vs omega")
    print("(heights in box coordinates; the wall moves in [0, 2], mean position y = 1)")
    print("| omega | y_max(n_1 + n_2) | y_max n_1 | y_max n_2 | <y>_1 | <y>_2 | pooled T_1/T_2 "
          "| wall power | wall-clock s |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    for w in (2, 3, 4, 5):
        res = run(with_rule(load_scene(f"paper_wall_harmonic_w{w}"), rule), **kw)
        pr = res["profiles"]
        tot = pr["density"].sum(axis=0)
        yk = [P.density_peak(pr["centres"], tot)] + [P.density_peak(pr["centres"], pr["density"][i])
                                                     for i in (0, 1)]
        # batch error of the total-density maximum (per-batch profiles)
        com = res["com"]
        nb = res["wall_power"].shape[0]
        cb = com[: (com.shape[0] // nb) * nb].reshape(nb, -1, 2).mean(axis=1)
        ce = cb.std(axis=0, ddof=1) / math.sqrt(nb)
        r, e = weighted_ratio(res)
        print(f"| {w} | {yk[0]:.2f} | {yk[1]:.2f} | {yk[2]:.2f} | {com.mean(0)[0]:.3f} +- "
              f"{ce[0]:.3f} | {com.mean(0)[1]:.3f} +- {ce[1]:.3f} | {r:.3f} +- {e:.3f} | "
              f"{res['wall_power'].sum(axis=1).mean():.2f} | {res['_wall']:.0f} |")
        rows.append((w, yk, res))
    return rows


def fm_table(quick, a_only_aware=False):
    kw = dict(particles=1000 if quick else 2000, time=60.0 if quick else 240.0,
              burn_in=30.0 if quick else 60.0, dt=0.02, bins=16, bin_ratio=6.0)
    print("\n## Feitosa-Menon comparison: m_1/m_2 = 0.3 (0.6 / 2), alpha = 0.93, thermal wall "
          "T_w = 20")
    print("| rule, wall | T_1/T_2 pooled | T_1/T_2 for y in [1, 6) | paper | experiment |")
    print("|---|---|---|---|---|")
    base = load_scene("paper_wall_feitosa_menon")
    d = base.to_dict()
    d["space"]["bottom_wall"]["mass_aware"] = False
    printed = Scene.from_dict(d, name=base.name + "_printed")
    for wall, sc in (("mass-aware", base), ("printed mass-blind", printed)):
        for rule in ("hard_sphere", "fixed_rate"):
            if a_only_aware and wall != "mass-aware":
                continue
            res = run(with_rule(sc, rule), **kw)
            r, e = weighted_ratio(res)
            rb, eb = weighted_ratio(res, 1.0, 6.0)
            print(f"| {rule}{' (tau_c = 0.16)' if rule == 'fixed_rate' else ''}, {wall} wall "
                  f"| {r:.3f} +- {e:.3f} | {rb:.3f} +- {eb:.3f} | 0.75 | 0.66 +- 0.06 |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--part", default="all", choices=["thermal", "omega", "fm", "all"])
    ap.add_argument("--omega-rule", default="hard_sphere", choices=["hard_sphere", "fixed_rate"])
    a = ap.parse_args(argv)
    if a.part in ("thermal", "all"):
        thermal_table(a.quick)
    if a.part in ("fm", "all"):
        fm_table(a.quick)
    if a.part in ("omega", "all"):
        omega_table(a.quick, a.omega_rule)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
