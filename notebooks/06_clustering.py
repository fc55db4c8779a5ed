# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 - The periodic box: temperatures, pdfs and clustering (paper Figs. 3-9)
#
# The paper's Sec. III B: a binary mixture ($m_1 = 0.5$, $m_2 = 5$) in a periodic 2-D box with
# the recipe-2 bath ($T_b = 1$, $\tau_c = 0.16$), simulated by the spatial DSMC of
# `dsmc_check.spatial` with both collision rules -- `hard_sphere` (the Boltzmann kernel in
# cells; its homogeneous limit is the equation of the grid solver) and `fixed_rate` (the paper's
# own rule: probability $dt/\tau_c$ per particle and step, partner within $r_B$ chosen
# proportionally to $|g|$) -- next to the homogeneous grid solver on the same parameters.
#
# Panels: (a) $T_1/T_2$ against $\alpha$ (Figs. 3-4); (b) rescaled component pdfs at the
# strongest inelasticity (Figs. 5-7); (c) $C(r)$ divided by the ideal-gas $C(r)$ for several
# $\tau_b$ and (d) its local slope $d\ln C/d\ln r$; (e) the correlation dimension $d_2$ (fitted
# over the range shaded in (d)) against $\tau_b$ (Fig. 9); (f) a positions snapshot.
#
# **Small mode** (CI) runs a box of $L = 10$ (100 real particles, where the clustering
# instability has little room) with few simulated particles and short runs; **full mode** runs
# the paper's box ($L^2 = 1000$) at the resolution of tests/benchmarks/spatial_clustering.py.
# Measured numbers for the full series are in the issue note (tests/benchmarks/spatial_*.py).

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI) or "full"
FULL = SIZE == "full"
ALPHAS = [0.2, 0.5, 0.8] if FULL else [0.2, 0.8]
TAUB = [1, 3, 10, 30, 100] if FULL else [1, 10]
BOX = 31.6227766 if FULL else 10.0
PARTICLES = 20_000 if FULL else 2_000
TIME = 200.0 if FULL else 30.0
CELL = 1.0 if FULL else None          # None: the engine's default (one mean free path)

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check.spatial import run as spatial_run
from kinetic.scene import Scene
from kinetic.methods.grid import solve

HERE = Path.cwd()
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
NREAL = int(round(BOX * BOX / 2))


def box_scene(alpha, tau_b, rule="hard_sphere"):
    d = {"name": f"box_a{alpha}_tb{tau_b}_{rule}", "system": {"dimension": 2},
         "space": {"box": [BOX, BOX]},
         "species": [{"name": "light", "mass": 0.5, "diameter": 1.0, "number": NREAL},
                     {"name": "heavy", "mass": 5.0, "diameter": 1.0, "number": NREAL}],
         "collisions": {"restitution": alpha},
         "bath": {"recipe": 2, "rate": 1.0 / tau_b, "temperature": 1.0}}
    if rule == "hard_sphere":
        d["system"]["collision_time"] = 0.16
    else:
        d["collisions"].update(rule="fixed_rate", collision_time=0.16)
    if CELL:
        d["dsmc"] = {"cell_size": CELL}
    return Scene.from_dict(d)


def homogeneous_twin(sc):
    d = sc.to_dict()
    d.pop("space")
    d.pop("dsmc", None)
    d["system"].pop("collision_time", None)
    for sp, n in zip(d["species"], sc.densities):
        sp.pop("number")
        sp["density"] = float(n)
    return Scene.from_dict(d)


t0 = time.perf_counter()
res = {}
for a in ALPHAS:
    hs = box_scene(a, 10)
    res[a, "grid"] = solve(homogeneous_twin(hs), preset="standard" if FULL else "draft")
    res[a, "hard_sphere"] = spatial_run(hs, particles=PARTICLES, time=TIME, seed=1)
    res[a, "fixed_rate"] = spatial_run(box_scene(a, 10, "fixed_rate"), particles=PARTICLES,
                                       time=TIME, seed=1)
    print(f"alpha = {a}: T1/T2 grid {float(res[a, 'grid'].temperature_ratio):.4f}, "
          f"hard_sphere {float(res[a, 'hard_sphere'].temperature_ratio):.4f} +- "
          f"{float(res[a, 'hard_sphere'].temperature_ratio_stderr):.4f}, fixed_rate "
          f"{float(res[a, 'fixed_rate'].temperature_ratio):.4f} +- "
          f"{float(res[a, 'fixed_rate'].temperature_ratio_stderr):.4f}")
clus = {tb: spatial_run(box_scene(0.2, tb), particles=PARTICLES, time=max(TIME, 3.0 * tb),
                        seed=2) for tb in TAUB}
for tb, ds in clus.items():
    print(f"tau_b = {tb}: d2 = {float(ds.correlation_dimension):.4f} +- "
          f"{float(ds.correlation_dimension_stderr):.4f}, density contrast "
          f"{ds.density_contrast.values.round(3)}")
print(f"{time.perf_counter() - t0:.0f} s")

# %%
fig, ax = plt.subplots(2, 3, figsize=(15, 9))
a_ = np.array(ALPHAS)
ax[0, 0].plot(a_, [float(res[a, "grid"].temperature_ratio) for a in ALPHAS], "k-",
              label="grid (homogeneous)")
for rule, mk in (("hard_sphere", "o"), ("fixed_rate", "s")):
    ax[0, 0].errorbar(a_, [float(res[a, rule].temperature_ratio) for a in ALPHAS],
                      [float(res[a, rule].temperature_ratio_stderr) for a in ALPHAS], fmt=mk,
                      label=f"spatial DSMC, {rule}")
ax[0, 0].set_xlabel(r"$\alpha$")
ax[0, 0].set_ylabel(r"$T_1/T_2$")
ax[0, 0].set_title("(a) temperature ratio, m = 0.5 and 5")
ax[0, 0].legend(fontsize=8)
am = min(ALPHAS)
w = res[am, "grid"].w_bin.values
for k, c in enumerate(("C0", "C3")):
    ax[0, 1].semilogy(w, res[am, "grid"].component_pdf.values[k], "-", color=c,
                      label=f"grid {res[am, 'grid'].species.values[k]}")
    for rule, mk in (("hard_sphere", "o"), ("fixed_rate", "s")):
        ax[0, 1].semilogy(w, res[am, rule].component_pdf.values[k], mk, ms=3, color=c,
                          mfc="none", label=f"{rule}")
ax[0, 1].semilogy(w, np.exp(-w ** 2 / 2) / np.sqrt(2 * np.pi), "k:", label="Gaussian")
ax[0, 1].set_xlim(-6, 6)
ax[0, 1].set_ylim(1e-6, 1)
ax[0, 1].set_title(f"(b) rescaled component pdfs, alpha = {am}")
ax[0, 1].legend(fontsize=7)
for tb, ds in clus.items():
    r = ds.r.values
    ax[0, 2].semilogx(r, ds.correlation.values / ds.correlation_ideal.values,
                      label=f"tau_b = {tb}")
    ax[1, 0].semilogx(r, ds.local_slope.values, label=f"tau_b = {tb}")
lo, hi = eval(clus[TAUB[0]].attrs["correlation_fit_range"])
ax[1, 0].axvspan(lo, hi, color="0.9")
ax[0, 2].set_title("(c) C(r) / C_ideal(r), alpha = 0.2")
ax[0, 2].set_xlabel("r")
ax[0, 2].legend(fontsize=8)
ax[1, 0].axhline(2, color="k", ls=":")
ax[1, 0].set_title("(d) local slope d ln C / d ln r")
ax[1, 0].set_xlabel("r")
ax[1, 0].legend(fontsize=8)
d2 = [float(clus[tb].correlation_dimension) for tb in TAUB]
d2e = [float(clus[tb].correlation_dimension_stderr) for tb in TAUB]
ax[1, 1].errorbar(TAUB, d2, d2e, fmt="o-")
ax[1, 1].axhline(2, color="k", ls=":")
ax[1, 1].set_xscale("log")
ax[1, 1].set_xlabel(r"$\tau_b$")
ax[1, 1].set_ylabel(r"$d_2$")
ax[1, 1].set_title(f"(e) correlation dimension ({lo:.2g} <= r <= {hi:.2g})")
last = clus[TAUB[-1]]
pos, spc = last.position.values, last.particle_species.values
for i, c in enumerate(("C0", "C3")):
    sel = np.flatnonzero(spc == i)[:: max(1, pos.shape[0] // 20000)]
    ax[1, 2].scatter(pos[sel, 0], pos[sel, 1], s=1, color=c, linewidths=0,
                     label=str(last.species.values[i]))
ax[1, 2].set_aspect("equal")
ax[1, 2].set_title(f"(f) positions, alpha = 0.2, tau_b = {TAUB[-1]}")
ax[1, 2].legend(fontsize=8, markerscale=5)
fig.tight_layout()
fig.savefig(FIG_DIR / "06_clustering.png", dpi=110)

# %% [markdown]
# Checks: the hard-sphere box follows the homogeneous grid solver where the bath keeps it
# uniform (a few per cent at most where it clusters); the fixed-rate rule differs (it collides
# twice per $\tau_c$ per particle and weighs partners by $|g|/\bar g$, not $|g|$); the
# correlation dimension does not exceed $d = 2$ beyond its error.

# %%
for a in ALPHAS:
    g, hs = res[a, "grid"], res[a, "hard_sphere"]
    z = (float(hs.temperature_ratio) - float(g.temperature_ratio)) / max(
        float(hs.temperature_ratio_stderr), 1e-4)
    assert abs(float(hs.temperature_ratio) / float(g.temperature_ratio) - 1) < 0.05, (a, z)
for tb in TAUB:
    ds = clus[tb]
    assert float(ds.correlation_dimension) < 2 + 4 * float(ds.correlation_dimension_stderr) + 0.01
    assert np.all(ds.position.values >= 0) and np.all(ds.position.values < BOX)
