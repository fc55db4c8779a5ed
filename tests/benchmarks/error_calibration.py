"""Calibration of the grid solver's error bars against a refined reference (a script).

    NUMBA_CACHE_DIR=/tmp/nbcache python tests/benchmarks/error_calibration.py
        [--out DIR (default error_calibration_out)] [--limit K] [--only NAME,...]
        [--timeout S] [--analyse-only] [--full-reference]

Suite: the built-in homogeneous scenes plus a seeded pairwise covering array (the construction of
``tests/benchmarks/extremes.py``) over

    restitution alpha          0.1, 0.5, 0.9, 1      (1 with white noise has no steady state:
                                                      0.99 there)
    mass ratio m_S/m_1         1, 10, 100            (3 species: 1, sqrt(ratio), ratio)
    species                    1, 2, 3
    concentration x_1          0.1, 0.5, 0.9         (the others share 1 - x_1 equally)
    diameter ratio s_S/s_1     1, 2
    tau_b / tau_c              0.3 (strong bath), 10, 300 (weak bath)
    dimension d                2, 3
    bath recipe                1, 2, white noise (recipe 2's injection, as in extremes.py)

Each scene is solved at every preset (``quick`` with its quadrature check switched on, which does
not change the values, so that the quadrature part is known for the calibration) and once as a
reference: the ``fine`` preset with grids (64, 128) and every quadrature size +50 %
(``REFERENCE``; grids (96, 192) cost 1.5x more, too much for a shared 2-core machine).  In 3-D
the refined reference takes more than 4 minutes per scene on a shared 2-core machine, so there
the ``fine`` preset is the reference of quick, draft and standard (its own error is 10-100x below
their true errors) and the fine preset's coverage is measured on the 2-D scenes only
(``--full-reference`` computes the refined reference in 3-D as well).  True error = |X(preset) - X(reference)| for X in temperature, temperature_ratio,
a2, a3 (per species).  The ingredients of the error model (grid and quadrature parts, identity
residuals) are stored per scene and preset, so both error models are evaluated on the same solves:

    before   sqrt(grid^2 + quadrature^2), quadrature = 0 for quick (the model until 2026-12)
    after    :func:`kinetic.methods.grid_budget.combine` (the current model)

Coverage = fraction of quantities with true error <= bar; also the median of bar / true error.
One JSON checkpoint per scene under ``<out>/scenes/`` (a rerun resumes), the summary in
``<out>/error_calibration.json`` and a markdown table printed and in ``<out>/error_calibration.md``.
Scenes whose reference takes longer than ``--timeout`` seconds are recorded as skipped.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

PRESET_NAMES = ("quick", "draft", "standard", "fine")
QUANTITIES = ("temperature", "temperature_ratio", "a2", "a3")
#: the reference: fine preset, grids (64, 128) (grid error (48/64)^4 = 0.32 of fine's, before
#: extrapolation), every quadrature size +50 %, no quadrature check of its own
REFERENCE = {"points": (64, 128), "partner": 9, "angles": 36, "impact": 15, "azimuths": 18,
             "quadrature_check": False}
#: the scenes the factors of the presets were chosen on (the first twelve of the suite that
#: finished); the others are held out, and their coverage is reported separately
CALIBRATED_ON = ("paper_default", "paper_fig2", "inelastic_alpha02_mass10", "elastic_mass10",
                 "one_species_white_noise", "three_species", "a0.9_S1_tb10_d2_rwhite_noise",
                 "a0.1_S1_tb300_d2_r2", "a1_S1_tb10_d2_r1", "a1_S1_tb0.3_d2_rwhite_noise",
                 "a0.5_S1_tb10_d2_r2", "a0.1_S2_m1_x0.1_s2_tb0.3_d2_r1")
BUILTIN = ("paper_default", "paper_fig2", "inelastic_alpha02_mass10", "elastic_mass10",
           "one_species_white_noise", "spheres_3d", "three_species")
FACTORS = {
    "alpha": (0.1, 0.5, 0.9, 1.0),
    "mass_ratio": (1.0, 10.0, 100.0),
    "species": (1, 2, 3),
    "x1": (0.1, 0.5, 0.9),
    "diameter_ratio": (1.0, 2.0),
    "tau_ratio": (0.3, 10.0, 300.0),
    "dimension": (2, 3),
    "recipe": ("1", "2", "white_noise"),
}


# ---------------------------------------------------------------------------- scenes
def design_points(seed: int = 3) -> list:
    """The covering-array points (dicts of factor levels)."""
    from extremes import covering_array

    return covering_array(FACTORS, 2, seed)


def point_label(p: dict) -> str:
    S = int(p["species"])
    s = f"a{p['alpha']:g}_S{S}"
    if S > 1:
        s += f"_m{p['mass_ratio']:g}_x{p['x1']:g}_s{p['diameter_ratio']:g}"
    return s + f"_tb{p['tau_ratio']:g}_d{p['dimension']}_r{p['recipe']}"


def point_scene(p: dict):
    """Scene of one design point (tau_c = 1, T_b = 1, m_1 = s_1 = 1)."""
    from kinetic.scene import Scene

    S = int(p["species"])
    alpha = float(p["alpha"])
    if alpha == 1.0 and p["recipe"] == "white_noise":
        alpha = 0.99
    R, s = float(p["mass_ratio"]), float(p["diameter_ratio"])
    frac = np.linspace(0.0, 1.0, S) if S > 1 else np.zeros(1)
    m = R ** frac
    sig = s ** frac
    x1 = float(p["x1"]) if S > 1 else 1.0
    x = [x1] + [(1.0 - x1) / (S - 1)] * (S - 1) if S > 1 else [1.0]
    tau_b = float(p["tau_ratio"])
    bath = {"recipe": p["recipe"], "temperature": 1.0}
    if p["recipe"] == "1":
        bath["rate"] = m[0] / tau_b
    elif p["recipe"] == "2":
        bath["rate"] = 1.0 / tau_b
    else:
        bath["noise"] = [2.0 / (mi * tau_b) for mi in m]
    d = {"name": point_label(p),
         "system": {"dimension": int(p["dimension"]), "collision_time": 1.0},
         "collisions": {"restitution": alpha},
         "bath": bath,
         "species": [{"name": f"s{i + 1}", "mass": float(m[i]), "diameter": float(sig[i]),
                      "concentration": float(x[i])} for i in range(S)]}
    return Scene.from_dict(d, name=d["name"])


def _too_costly(p) -> bool:
    """Three species in 3-D with a weak bath: several minutes per reference solve (left out)."""
    return int(p["species"]) == 3 and int(p["dimension"]) == 3 and float(p["tau_ratio"]) > 100


def suite(seed: int = 3) -> list:
    """[(name, scene factory)] of the whole suite: the 2-D built-ins, then the design points
    (2-D first, fewer species first), then the 3-D built-in: cheapest first."""
    from kinetic.scene import load_scene

    out = [(n, (lambda n=n: load_scene(n))) for n in BUILTIN if n != "spheres_3d"]
    pts = [p for p in design_points(seed) if not _too_costly(p)]
    pts.sort(key=lambda p: (int(p["dimension"]), int(p["species"])))
    out += [(point_label(p), (lambda p=p: point_scene(p))) for p in pts]
    return out + [("spheres_3d", lambda: load_scene("spheres_3d"))]


# ---------------------------------------------------------------------------- solves
class _Timeout(Exception):
    pass


def _alarm(_sig, _frame):
    raise _Timeout()


def record_of(ds) -> dict:
    """What the calibration needs from one grid dataset: values, the error model's parts and
    reported errors, identity residuals, status."""
    budget = json.loads(ds.attrs["error_budget"])
    rec = {"status": int(ds["status"]), "message": ds.attrs.get("message", ""),
           "iterations": int(ds["iterations"]), "wall": float(ds["wall_time"]),
           "energy_residual": np.atleast_1d(ds["energy_residual"].values).tolist(),
           "fourth_moment_residual": np.atleast_1d(ds["fourth_moment_residual"].values).tolist(),
           "values": {}, "reported": {}, "grid": {}, "quadrature": {}}
    for k in QUANTITIES:
        if k not in ds:
            continue
        rec["values"][k] = np.atleast_1d(ds[k].values).tolist()
        rec["reported"][k] = np.atleast_1d(ds[k + "_error"].values).tolist()
        part = budget[k]
        rec["grid"][k] = np.atleast_1d(part["grid"]).tolist()
        q = part.get("quadrature")
        rec["quadrature"][k] = (np.atleast_1d(q).tolist() if not isinstance(q, str) else None)
    return rec


def run_scene(name, factory, timeout, full_reference=False, presets=PRESET_NAMES,
              reference="refined") -> dict:
    """The presets and the reference on one scene (in 3-D, or with ``reference = "fine"``, the
    fine preset stands in for the reference unless ``full_reference``)."""
    from kinetic.methods.grid import solve

    out = {"scene": name, "presets": {}}
    scene = factory()
    out["dimension"], out["species"] = scene.dimension, scene.n_species
    old = signal.signal(signal.SIGALRM, _alarm)
    try:
        for P in PRESET_NAMES:
            if P not in presets and P != "fine":
                continue
            kw = {"quadrature_check": True} if P == "quick" else {}
            signal.alarm(int(timeout))
            ds = solve(scene, preset=P, **kw)
            signal.alarm(0)
            out["presets"][P] = record_of(ds)
        if (scene.dimension == 3 or reference == "fine") and not full_reference:
            out["reference"] = out["presets"]["fine"]
            out["reference_kind"] = "fine preset"
        else:
            signal.alarm(int(timeout))
            t0 = time.perf_counter()
            ds = solve(scene, preset="fine", **REFERENCE)
            signal.alarm(0)
            out["reference"] = record_of(ds)
            out["reference"]["wall"] = time.perf_counter() - t0
            out["reference_kind"] = "refined"
    except _Timeout:
        out["skipped"] = f"a solve took longer than {timeout:g} s"
    except Exception as exc:  # noqa: BLE001 - a refused scene is recorded and left out
        out["skipped"] = f"{type(exc).__name__}: {exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return out


# ---------------------------------------------------------------------------- models
def bars_before(rec: dict, preset: str) -> dict:
    """The error model before calibration: sqrt(grid^2 + quadrature^2), none for quick."""
    out = {}
    for k, g in rec["grid"].items():
        q = rec["quadrature"][k] if preset != "quick" and rec["quadrature"][k] is not None \
            else [0.0] * len(g)
        out[k] = np.hypot(np.asarray(g, float), np.asarray(q, float))
    return out


def bars_after(rec: dict, preset: str) -> dict:
    """The current error model (``kinetic.methods.grid_budget.combine``) from the same parts."""
    from kinetic.grid.presets import PRESETS
    from kinetic.methods.grid_budget import combine

    p = PRESETS[preset]
    grid = {k: np.asarray(v, float) for k, v in rec["grid"].items()}
    quad = ({k: np.asarray(v, float) for k, v in rec["quadrature"].items()}
            if p.quadrature_check else None)
    values = {k: np.asarray(v, float) for k, v in rec["values"].items()}
    return combine(p, values, grid, quad, np.asarray(rec["energy_residual"], float),
                   np.asarray(rec["fourth_moment_residual"], float))[0]


def table_rows(results: list, model) -> dict:
    """{preset: {quantity or "all": (n, coverage, median bar/true, worst true/bar)}}."""
    rows = {}
    for P in PRESET_NAMES:
        per = {k: ([], []) for k in QUANTITIES}
        for r in results:
            if ("skipped" in r or P not in r["presets"]
                    or (P == "fine" and r.get("reference_kind") == "fine preset")):
                continue
            rec, ref = r["presets"][P], r["reference"]
            bars = model(rec, P)
            for k in rec["values"]:
                true = np.abs(np.asarray(rec["values"][k]) - np.asarray(ref["values"][k]))
                per[k][0].extend(true.tolist())
                per[k][1].extend(np.asarray(bars[k], float).tolist())
        rows[P] = {}
        allt, allb = [], []
        for k, (t, b) in per.items():
            allt += t
            allb += b
            rows[P][k] = _stats(t, b)
        rows[P]["all"] = _stats(allt, allb)
    return rows


def _stats(t, b):
    t, b = np.asarray(t, float), np.asarray(b, float)
    if t.size == 0:
        return (0, math.nan, math.nan, math.nan)
    cov = float(np.mean(b >= t))
    # ratios where the true error is above round-off (elastic scenes have exact values)
    ok = t > 1e-12
    med = float(np.median(b[ok] / t[ok])) if ok.any() else math.nan
    # a zero bar with a nonzero error (the old model on exact values) is an infinite miss
    with np.errstate(divide="ignore", invalid="ignore"):
        worst = float(np.max(np.where(b > 0, t / b, np.where(t > 0, np.inf, 0.0))))
    return (int(t.size), cov, med, worst)


def markdown(before, after, n_scenes, skipped) -> str:
    lines = [f"Error-bar calibration: {n_scenes} scenes solved, {len(skipped)} skipped "
             f"({', '.join(skipped) or 'none'}); reference = fine preset with points "
             f"{REFERENCE['points']}, quadrature +50 %.", "",
             "| preset | quantity | n | coverage before | median bar/true before | worst true/bar "
             "before | coverage after | median bar/true after | worst true/bar after |",
             "|---|---|---|---|---|---|---|---|---|"]
    for P in PRESET_NAMES:
        for k in QUANTITIES + ("all",):
            nb, cb, mb, wb = before[P][k]
            na, ca, ma, wa = after[P][k]
            if nb == 0:
                continue
            name = f"**{k}**" if k == "all" else k
            lines.append(f"| {P} | {name} | {nb} | {cb:.1%} | {mb:.3g} | {wb:.3g} | {ca:.1%} | "
                         f"{ma:.3g} | {wa:.3g} |")
    return "\n".join(lines) + "\n"


def analyse(outdir) -> str:
    sdir = os.path.join(outdir, "scenes")
    results = []
    for fn in sorted(os.listdir(sdir)):
        with open(os.path.join(sdir, fn)) as fh:
            results.append(json.load(fh))
    done = [r for r in results if "skipped" not in r]
    skipped = [r["scene"] for r in results if "skipped" in r]
    before, after = table_rows(done, bars_before), table_rows(done, bars_after)
    md = markdown(before, after, len(done), skipped)
    held = [r for r in done if r["scene"] not in CALIBRATED_ON]
    held_rows = table_rows(held, bars_after) if held else {}
    if held:
        md += (f"\nHeld-out scenes (not used to choose the factors: {len(held)}, "
               f"{', '.join(r['scene'] for r in held)}), current model:\n\n"
               "| preset | n | coverage | median bar/true | worst true/bar |\n|---|---|---|---|---|\n")
        for P in PRESET_NAMES:
            n, c, m, w = held_rows[P]["all"]
            if n:
                md += f"| {P} | {n} | {c:.1%} | {m:.3g} | {w:.3g} |\n"
    with open(os.path.join(outdir, "error_calibration.json"), "w") as fh:
        json.dump({"reference": {k: list(v) if isinstance(v, tuple) else v
                                 for k, v in REFERENCE.items()},
                   "scenes": [r["scene"] for r in done], "skipped": skipped,
                   "before": before, "after": after, "calibrated_on": list(CALIBRATED_ON),
                   "held_out_after": held_rows}, fh, indent=1)
    with open(os.path.join(outdir, "error_calibration.md"), "w") as fh:
        fh.write(md)
    return md


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="error_calibration_out")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--limit", type=int, default=None, help="only the first K scenes")
    ap.add_argument("--only", default=None, help="comma-separated scene names")
    ap.add_argument("--timeout", type=float, default=240.0, help="seconds per solve")
    ap.add_argument("--analyse-only", action="store_true")
    ap.add_argument("--full-reference", action="store_true",
                    help="the refined reference in 3-D too (minutes per scene)")
    ap.add_argument("--list", action="store_true", help="print the suite and stop")
    ap.add_argument("--presets", default=",".join(PRESET_NAMES),
                    help="comma-separated presets to solve (fine is always solved)")
    ap.add_argument("--reference", choices=("refined", "fine"), default="refined",
                    help="the reference: refined fine grids (default) or the fine preset "
                         "(enough for quick and draft, whose errors are 10-100x larger)")
    ap.add_argument("--exclude-from", default=None,
                    help="a folder of earlier scene checkpoints whose scenes are left out "
                         "(a fresh held-out set)")
    args = ap.parse_args(argv)
    os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/nbcache")
    todo = suite(args.seed)
    if args.list:
        for name, _ in todo:
            print(name)
        print(f"{len(todo)} scenes")
        return 0
    if args.only:
        want = set(args.only.split(","))
        todo = [t for t in todo if t[0] in want]
    if args.exclude_from:
        seen = {f[:-5] for f in os.listdir(os.path.join(args.exclude_from, "scenes"))}
        todo = [t for t in todo if t[0] not in seen]
    if args.limit:
        todo = todo[:args.limit]
    sdir = os.path.join(args.out, "scenes")
    os.makedirs(sdir, exist_ok=True)
    if not args.analyse_only:
        for k, (name, factory) in enumerate(todo):
            path = os.path.join(sdir, name + ".json")
            if os.path.exists(path):
                continue
            t0 = time.perf_counter()
            r = run_scene(name, factory, args.timeout, args.full_reference,
                          tuple(args.presets.split(",")), args.reference)
            r["wall_total"] = time.perf_counter() - t0
            with open(path + ".tmp", "w") as fh:
                json.dump(r, fh)
            os.replace(path + ".tmp", path)
            print(f"[{k + 1:2d}/{len(todo)}] {name:<44} {r['wall_total']:6.1f} s "
                  f"{r.get('skipped', '')}", flush=True)
    print(analyse(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
