"""Numerical stability of the grid solver at the extremes of the parameter space (a script).

    NUMBA_CACHE_DIR=/tmp/numba_cache python tests/benchmarks/extremes.py [--preset draft]
        [--out DIR] [--seed 6] [--limit K] [--tiny]

Factors and levels (docs/physics.md; two species, m_1 = 1, s_1 = 1, T_b = 1, collision_time
tau_c = 1 fixed, so the densities follow from the concentrations):

    restitution alpha         0.05, 0.2, 0.5, 0.9, 0.99, 1
    mass ratio m_2/m_1        1, 10, 100, 1000
    concentration x_1         1e-3, 0.5, 0.999
    diameter ratio s_2/s_1    1, 5
    tau_b / tau_c             0.1, 1, 10, 100, 1e3, 1e4
    dimension d               2, 3
    bath recipe               1 (gamma = m_1 / tau_b), 2 (beta = 1 / tau_b),
                              white noise (xi_i^2 = 2 T_b / (m_i tau_b): recipe 2's injection)

The design is a pairwise covering array (every level of every factor and every pair of levels of
every pair of factors in at least one point; greedy AETG-style construction, seeded), plus the
corners: a strength-3 covering of the extreme levels of all factors (every triple of extreme
levels at least once).

Acceptance of a point: either the solver returns status ok with f > 0 and finite at every node,
|mass residual| < 1e-12 per species, |energy residual| < ENERGY_BOUND[preset], T_i finite and
positive, and the grid reaching the tail depth (the solver reports status 1 otherwise) -- or it
refuses with ``SolverError`` / a non-ok status whose message names the limit (``refused``).
(The energy residual is accepted if it is below the bound either relative to the bath injection,
the solver's own normalisation, or relative to the gross collisional energy exchange: with a weak
bath, tau_b/tau_c = 1e4, the former divides by a tiny number; such points carry a note.)
Anything else (another exception, NaN, a status-ok result failing a check) is a ``FAIL``.

Writes ``<out>/extremes_<preset>.csv`` and ``.md`` (summary table) and prints the table.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
import traceback

FACTORS = {
    "alpha": (0.05, 0.2, 0.5, 0.9, 0.99, 1.0),
    "mass_ratio": (1.0, 10.0, 100.0, 1000.0),
    "x1": (1e-3, 0.5, 0.999),
    "diameter_ratio": (1.0, 5.0),
    "tau_ratio": (0.1, 1.0, 10.0, 100.0, 1e3, 1e4),
    "dimension": (2, 3),
    "recipe": ("1", "2", "white_noise"),
}
#: bound on |energy residual| (relative to the bath injection, docs/physics.md#exact-identities) per preset
ENERGY_BOUND = {"tiny": 5e-2, "draft": 1e-2, "standard": 1e-3, "fine": 1e-4}
MASS_BOUND = 1e-12
#: solver options of the CI ("tiny") runs: one small grid, draft quadrature
TINY = {"points": (12,), "sizing_points": 12}


# ---------------------------------------------------------------------------- design
def covering_array(levels: dict, strength: int = 2, seed: int = 6, candidates: int = 40):
    """Greedy covering array of the given strength (AETG-like): rows are added one at a time,
    each the best of ``candidates`` random greedy constructions (factors in random order, each
    set to the level covering most still-uncovered t-tuples with the factors already set).
    Returns a list of dicts {factor: level}."""
    import random

    rnd = random.Random(seed)
    names = list(levels)
    idx = {f: range(len(levels[f])) for f in names}
    uncovered = set()
    for combo in itertools.combinations(range(len(names)), strength):
        for lv in itertools.product(*(idx[names[c]] for c in combo)):
            uncovered.add((combo, lv))

    def gain(row, fixed):
        n = 0
        for combo in itertools.combinations(sorted(fixed), strength):
            if (combo, tuple(row[c] for c in combo)) in uncovered:
                n += 1
        return n

    rows = []
    while uncovered:
        best, best_n = None, -1
        # seed each candidate with one uncovered tuple so progress is guaranteed
        seeds = rnd.sample(sorted(uncovered), min(candidates, len(uncovered)))
        for combo, lv in seeds:
            row = dict(zip(combo, lv))
            order = [k for k in range(len(names)) if k not in row]
            rnd.shuffle(order)
            for k in order:
                scores = []
                for level in idx[names[k]]:
                    row[k] = level
                    scores.append((gain(row, row.keys()), rnd.random(), level))
                row[k] = max(scores)[2]
            n = gain(row, row.keys())
            if n > best_n:
                best, best_n = dict(row), n
        for combo in itertools.combinations(range(len(names)), strength):
            uncovered.discard((combo, tuple(best[c] for c in combo)))
        rows.append({names[k]: levels[names[k]][best[k]] for k in range(len(names))})
    return rows


def design(seed: int = 6):
    """(pairwise covering array, corner cover) as lists of points."""
    pairs = covering_array(FACTORS, 2, seed)
    ext = {f: (v[0], v[-1]) if f != "recipe" else v for f, v in FACTORS.items()}
    corners = covering_array(ext, 3, seed)
    return pairs, corners


# ---------------------------------------------------------------------------- scenes
def make_scene(p: dict):
    """Scene of one design point (two species, tau_c = 1, T_b = 1)."""
    from kinetic.scene import Scene

    tau_b = float(p["tau_ratio"])  # tau_c = 1
    m = [1.0, float(p["mass_ratio"])]
    x1 = float(p["x1"])
    bath = {"recipe": p["recipe"], "temperature": 1.0}
    if p["recipe"] == "1":
        bath["rate"] = m[0] / tau_b
    elif p["recipe"] == "2":
        bath["rate"] = 1.0 / tau_b
    else:
        bath["noise"] = [2.0 / (mi * tau_b) for mi in m]
    d = {"name": label(p),
         "system": {"dimension": int(p["dimension"]), "collision_time": 1.0},
         "collisions": {"restitution": float(p["alpha"])},
         "bath": bath,
         "species": [{"name": "s1", "mass": m[0], "diameter": 1.0, "concentration": x1},
                     {"name": "s2", "mass": m[1], "diameter": float(p["diameter_ratio"]),
                      "concentration": 1.0 - x1}]}
    return Scene.from_dict(d, name=d["name"])


def label(p: dict) -> str:
    return (f"a{p['alpha']:g}_m{p['mass_ratio']:g}_x{p['x1']:g}_s{p['diameter_ratio']:g}"
            f"_tb{p['tau_ratio']:g}_d{p['dimension']}_r{p['recipe']}")


# ---------------------------------------------------------------------------- checks
def check_point(p: dict, preset: str = "draft", **overrides) -> dict:
    """Run the grid solver on one design point and classify the outcome.

    Returns a dict with ``outcome`` in {"ok", "refused", "FAIL"}, ``reason`` (the failed check or
    the solver's message) and the measured quantities."""
    import numpy as np
    from kinetic.scene import SceneError
    from kinetic.errors import SolverError
    from kinetic.methods.grid import solve

    bound_key = "tiny" if overrides.get("points") == TINY["points"] else preset
    out = {"point": label(p), **{k: p[k] for k in FACTORS}, "preset": preset,
           "energy_bound": ENERGY_BOUND[bound_key]}
    t0 = time.perf_counter()
    try:
        scene = make_scene(p)
        ds = solve(scene, preset=preset, **overrides)
    except (SolverError, SceneError) as exc:
        out.update(outcome="refused", reason=f"{type(exc).__name__}: {exc}",
                   wall=time.perf_counter() - t0)
        return out
    except Exception as exc:  # noqa: BLE001 - any other exception is a failure to report
        out.update(outcome="FAIL", reason=f"exception {type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=4), wall=time.perf_counter() - t0)
        return out
    out["wall"] = time.perf_counter() - t0
    f = ds["f"].values
    T = ds["temperature"].values
    mres = np.abs(ds["mass_residual"].values)
    eres = np.abs(ds["energy_residual"].values)
    # the solver's residual is relative to the bath injection 2 d D_i n_i; with a weak bath the
    # same absolute error relative to the gross collisional exchange 2 d n_i (T_i/m_i) nu_i,
    # nu_i = sum_j n_j sigma_ij^(d-1) B_1 <|g_ij|> (docs/physics.md#units), is the meaningful scale
    from kinetic.scene import angular_b
    dim = scene.dimension
    nu = np.array([sum(scene.densities[j] * scene.sigma[i, j] ** (dim - 1) * angular_b(1, dim)
                       * np.sqrt(2 * (T[i] / scene.masses[i] + T[j] / scene.masses[j]))
                       * math.gamma((dim + 1) / 2) / math.gamma(dim / 2)
                       for j in range(scene.n_species)) for i in range(scene.n_species)])
    eres_coll = eres * scene.diffusion * scene.masses / (np.abs(T) * nu)
    out["energy_residual_collisional"] = float(np.max(eres_coll))
    status = int(ds["status"])
    msg = ds.attrs.get("message", "")
    out.update(status=status, message=msg, T1=float(T[0]), T2=float(T[1]),
               ratio=float(ds["temperature_ratio"]), a2_1=float(ds["a2"][0]),
               a2_2=float(ds["a2"][1]), mass_residual=float(np.max(mres)),
               energy_residual=float(np.max(eres)),
               f4_residual=float(np.max(np.abs(ds["fourth_moment_residual"].values))),
               c_max=json.dumps(np.round(ds["c_max"].values, 2).tolist()),
               iterations=int(ds["iterations"]))
    problems = []
    finite = all(np.all(np.isfinite(ds[v].values)) for v in
                 ("temperature", "a2", "a3", "energy_residual", "mass_residual"))
    if not np.all(np.isfinite(f)):
        problems.append("non-finite f")
    elif not np.all(f > 0):
        problems.append(f"f <= 0 at {int(np.sum(f <= 0))} nodes")
    if not finite:
        problems.append("non-finite scalar output")
    if status == 0:
        if np.any(~np.isfinite(T)) or np.any(T <= 0):
            problems.append(f"T = {T.tolist()}")
        if not np.all(mres < MASS_BOUND):
            problems.append(f"mass residual {np.max(mres):.1e} >= {MASS_BOUND:g}")
        if not np.all(np.minimum(eres, eres_coll) < out["energy_bound"]):
            problems.append(f"energy residual {np.max(eres):.1e} (relative to the collisional "
                            f"exchange {np.max(eres_coll):.1e}) >= {out['energy_bound']:g}")
        elif not np.all(eres < out["energy_bound"]):
            out["note"] = (f"energy residual {np.max(eres):.1e} relative to the (weak) bath "
                           f"injection; {np.max(eres_coll):.1e} relative to the collisional "
                           "exchange (accepted on the latter)")
        out["outcome"] = "FAIL" if problems else "ok"
        out["reason"] = "; ".join(problems) if problems else ""
    else:
        # a non-ok status is acceptable only with finite output and a message naming the limit
        if problems or not msg:
            out["outcome"] = "FAIL"
            out["reason"] = f"status {status} ({msg!r}) with " + "; ".join(problems or ["no message"])
        else:
            out["outcome"] = "refused"
            out["reason"] = f"status {status}: {msg}"
    return out


def _worker_call(p, preset, over):
    return check_point(p, preset, **over)


class Runner:
    """Runs check_point in a spawned worker process (numba's pool is not fork-safe), killing and
    restarting it when a point exceeds ``timeout`` seconds (recorded as a FAIL: a hang)."""

    def __init__(self, timeout):
        import multiprocessing as mp

        self.ctx = mp.get_context("spawn")
        self.timeout = timeout
        self.pool = None

    def __call__(self, p, preset, over):
        import multiprocessing as mp

        if self.pool is None:
            self.pool = self.ctx.Pool(1)
        t0 = time.perf_counter()
        job = self.pool.apply_async(_worker_call, (p, preset, over))
        try:
            return job.get(self.timeout)
        except mp.TimeoutError:
            self.pool.terminate()
            self.pool = None
            return {"point": label(p), **{k: p[k] for k in FACTORS}, "preset": preset,
                    "outcome": "FAIL", "wall": time.perf_counter() - t0,
                    "reason": f"no result within {self.timeout:g} s (killed): hang or far too slow"}

    def close(self):
        if self.pool is not None:
            self.pool.close()
            self.pool.join()


# ---------------------------------------------------------------------------- tables
def markdown(rows, head) -> str:
    cols = ["point", "outcome", "wall", "ratio", "a2_1", "a2_2", "energy_residual",
            "energy_residual_collisional", "mass_residual", "reason", "note"]
    lines = [head, "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        vals = []
        for c in cols:
            v = r.get(c, "")
            if isinstance(v, float):
                v = f"{v:.3g}" if c != "wall" else f"{v:.1f}"
            vals.append(str(v).replace("|", "/")[:160])
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="draft", choices=("draft", "standard", "fine"))
    ap.add_argument("--tiny", action="store_true", help="CI grids: points (12,), sizing 12")
    ap.add_argument("--out", default="extremes-results")
    ap.add_argument("--seed", type=int, default=6)
    ap.add_argument("--limit", type=int, default=None, help="only the first K points")
    ap.add_argument("--design-only", action="store_true")
    ap.add_argument("--timeout", type=float, default=600.0,
                    help="seconds per point (a worker process is killed and restarted past it)")
    args = ap.parse_args(argv)
    os.environ.setdefault("NUMBA_CACHE_DIR", "/tmp/numba_cache")
    import platform
    from datetime import datetime, timezone

    import pandas as pd

    pairs, corners = design(args.seed)
    n_full = math.prod(len(v) for v in FACTORS.values())
    print(f"design: pairwise covering array {len(pairs)} points (full product {n_full}), "
          f"corner cover (strength 3 over extreme levels) {len(corners)} points, seed {args.seed}")
    pts = [("pairs", p) for p in pairs] + [("corner", p) for p in corners]
    if args.design_only:
        for kind, p in pts:
            print(kind, label(p))
        return 0
    if args.limit:
        pts = pts[:args.limit]
    over = dict(TINY) if args.tiny else {}
    rows = []
    t_all = time.perf_counter()
    runner = Runner(args.timeout)
    for k, (kind, p) in enumerate(pts):
        r = runner(p, args.preset, over)
        r["design"] = kind
        rows.append(r)
        print(f"[{k + 1:3d}/{len(pts)}] {r['outcome']:<7} {r['wall']:6.1f} s  {r['point']:<46} "
              f"{r.get('reason', '')[:150]}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    tag = args.preset + ("_tiny" if args.tiny else "")
    base = os.path.join(args.out, f"extremes_{tag}")
    pd.DataFrame(rows).to_csv(base + ".csv", index=False)
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    counts = {o: sum(r["outcome"] == o for r in rows) for o in ("ok", "refused", "FAIL")}
    head = (f"Extremes matrix, preset {args.preset}{' (tiny grids)' if args.tiny else ''}, "
            f"{stamp}, {platform.node()} ({os.cpu_count()} cores): {len(rows)} points "
            f"({len(pairs)} pairwise + {len(corners)} corners), ok {counts['ok']}, refused "
            f"{counts['refused']}, FAIL {counts['FAIL']}; energy bound "
            f"{ENERGY_BOUND['tiny' if args.tiny else args.preset]:g}, mass bound {MASS_BOUND:g}; "
            f"total {time.perf_counter() - t_all:.0f} s")
    md = markdown(rows, head)
    with open(base + ".md", "w") as fh:
        fh.write(md)
    print("\n" + head)
    for r in rows:
        if r["outcome"] != "ok":
            print(f"  {r['outcome']:<7} {r['point']}: {r.get('reason', '')}")
    print(f"wrote {base}.csv, {base}.md")
    runner.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
