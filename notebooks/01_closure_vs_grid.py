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
# # 01 - Maxwellian closure against the grid solver (paper Figs. 1 and 2)
#
# $T_1/T_2$ against a common restitution coefficient $\alpha$ for a 2-D binary mixture in a heat
# bath with friction, $T_b = 1$, equal concentrations ($n_1 = n_2 = 0.5$, diameters 1, $m_1 = 0.5$),
# recipe 1 ($\gamma = 0.1$, friction $\gamma/m_i$) and recipe 2 ($\beta = 0.1$, friction $\beta$
# for both species), several mass ratios $m_1/m_2$ ($m_1$ fixed). Lines: the Maxwellian closure
# (docs/physics.md#closure, the paper's Eq. (T1T2)); points: the grid solver of the full Boltzmann equation,
# with its own error estimate.
#
# **Paper vs us.** The paper solved only the closure here and found that recipe 2 gives a
# $T_1/T_2$ that *increases* with $m_1/m_2$, recipe 1 the opposite trend. We reproduce both trends
# exactly (same closure equations, corrected collision rule). The grid solver, which does not
# assume Maxwellians, shows how far off the closure is: see the summary cell at the end for the
# numbers of this run. Small mode, $m_1/m_2 = 0.1$: the closure is off by $+2.4\,\%$ (recipe 1)
# and $+1.2\,\%$ (recipe 2) at $\alpha = 0.3$, and by $-1.2\,\%$ and $-0.85\,\%$ at $\alpha = 0.9$.
# The sign of the error follows the sign of the light species' $a_2$ (positive for strong
# inelasticity, negative above $\alpha \approx 0.7$, the Sonine sign change near $1/\sqrt 2$), so
# the closure's error is not monotonic in $\alpha$ and vanishes only at $\alpha = 1$. The deviation
# is far larger than the grid's error bars ($10^{-4}$-$10^{-3}$ relative in draft), so it is a
# property of the closure, not noise; it never exceeds a few percent, i.e. the closure is a good
# first estimate of $T_1/T_2$ but not a quantitative one at the percent level.
# The paper could not quantify this: its DSMC (Figs. 3-4) used a different collision-partner
# selection and other parameters, so it never compared the closure with the exact kinetic answer.

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~10 s) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "draft"
MASS_RATIOS = [0.1, 0.2, 0.5, 2.0, 5.0]                   # m1/m2 for the closure curves
GRID_MASS_RATIOS = [0.1, 0.5, 2.0] if FULL else [0.1]      # where the grid solver is run
GRID_ALPHAS = [0.1, 0.3, 0.5, 0.7, 0.9] if FULL else [0.3, 0.9]

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from kinetic.closure import closure_temperatures
from kinetic.scene import load_scene
from kinetic.methods.grid import solve

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()

base = load_scene("paper_fig2")          # recipe 2, beta = 0.1, T_b = 1, n = 0.5/0.5, m1 = 0.5
RECIPES = {"1": {"bath.recipe": "1", "bath.rate": 0.1},   # gamma = 0.1
           "2": {"bath.recipe": "2", "bath.rate": 0.1}}   # beta = 0.1


def scene_for(recipe, ratio, alpha):
    return base.with_fields({**RECIPES[recipe], "mass_ratio": ratio,
                             "collisions.restitution": alpha})


# %% [markdown]
# ## Closure curves

# %%
alphas = np.linspace(0.05, 1.0, 39)
closure = {}
for rec in RECIPES:
    for r in MASS_RATIOS:
        closure[rec, r] = np.array([closure_temperatures(scene_for(rec, r, a)).temperature_ratio
                                    for a in alphas])

# %% [markdown]
# ## Grid solver on top

# %%
grid = {}
for rec in RECIPES:
    for r in GRID_MASS_RATIOS:
        for a in GRID_ALPHAS:
            sc = scene_for(rec, r, a)
            ds = solve(sc, preset=PRESET)
            grid[rec, r, a] = dict(ratio=float(ds.temperature_ratio),
                                   err=float(ds.temperature_ratio_error),
                                   status=int(ds.status),
                                   closure=closure_temperatures(sc).temperature_ratio,
                                   a2=ds.a2.values.copy())
rows = []
for (rec, r, a), g in grid.items():
    dev = 100 * (g["closure"] - g["ratio"]) / g["ratio"]
    rows.append((rec, r, a, g["ratio"], g["err"], g["closure"], dev, g["status"]))
    print(f"recipe {rec}  m1/m2 = {r:4.2f}  alpha = {a:.2f}:  grid {g['ratio']:.5f} +- "
          f"{g['err']:.1e}   closure {g['closure']:.5f}   (closure - grid)/grid = {dev:+.2f} %"
          f"   a2 = {g['a2'].round(4)}")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
colors = plt.cm.viridis(np.linspace(0, 0.9, len(MASS_RATIOS)))
for ax, rec in zip(axes, RECIPES):
    for c, r in zip(colors, MASS_RATIOS):
        ax.plot(alphas, closure[rec, r], color=c, label=f"closure, $m_1/m_2$ = {r:g}")
        pts = [(a, g["ratio"], g["err"]) for (rr, q, a), g in grid.items() if rr == rec and q == r]
        if pts:
            a_, y_, e_ = np.array(pts).T
            ax.errorbar(a_, y_, yerr=e_, fmt="o", color=c, mec="k", label=f"grid, $m_1/m_2$ = {r:g}")
    ax.axhline(1, color="0.6", lw=0.8)
    ax.set_xlabel(r"restitution $\alpha$")
    ax.set_ylabel(r"$T_1/T_2$")
    ax.set_yscale("log")
    name = r"recipe 1, $\gamma = 0.1$" if rec == "1" else r"recipe 2, $\beta = 0.1$"
    ax.set_title(f"{name} (paper Fig. {rec})")
axes[1].legend(fontsize=7, ncol=2)
fig.tight_layout()
fig.savefig(FIG_DIR / "01_closure_vs_grid.png", dpi=110)

# %% [markdown]
# ## Checks
# Closure: elastic limit and the opposite trends of the two recipes. Grid: converged, error bars
# small, and the closure's deviation from it is real (many error bars) but at most a few percent.

# %%
i1 = np.argmin(abs(alphas - 1.0))
for key, curve in closure.items():
    assert abs(curve[i1] - 1.0) < 1e-9, (key, curve[i1])          # alpha = 1: equipartition
ih = np.argmin(abs(alphas - 0.5))
r2 = [closure["2", r][ih] for r in MASS_RATIOS]
r1 = [closure["1", r][ih] for r in MASS_RATIOS]
assert np.all(np.diff(r2) > 0), r2        # recipe 2: T1/T2 increases with m1/m2
assert np.all(np.diff(r1) < 0), r1        # recipe 1: the opposite trend
print("closure at alpha = 0.5, recipe 2:", np.round(r2, 4))
print("closure at alpha = 0.5, recipe 1:", np.round(r1, 4))

# %%
devs = np.array([row[6] for row in rows])
errs = np.array([row[4] / row[3] * 100 for row in rows])     # grid error in percent
assert all(row[7] == 0 for row in rows), "grid solver did not converge"
assert np.all(errs < 0.5), errs                       # grid error estimate below 0.5 %
assert np.all(np.abs(devs) < 4.0), devs               # the closure is off by at most a few %
sig = {row[2]: row[6] / (row[4] / row[3] * 100) for row in rows}   # deviation / grid error
lo, hi = min(GRID_ALPHAS), max(GRID_ALPHAS)
# sign of (closure - grid)/grid of T1/T2: with species 1 the lighter (m1/m2 < 1) the closure is
# high at strong inelasticity and low near elastic; for m1/m2 > 1 the species swap roles
def expected_sign(ratio, alpha):
    s = 1.0 if alpha == lo else -1.0
    return s if ratio < 1 else -s


assert all(np.sign(row[6]) == expected_sign(row[1], row[2])
           for row in rows if row[2] in (lo, hi)), rows
assert all(abs(row[6]) / (row[4] / row[3] * 100) > 3 for row in rows if row[2] in (lo, hi)), rows
a2_light = [(a, g["a2"][0 if r < 1 else 1]) for (rec, r, a), g in grid.items()]  # lighter species
assert all(v > 0 for a, v in a2_light if a == lo), a2_light   # ... following the sign of the
assert all(v < 0 for a, v in a2_light if a == hi), a2_light   # light species' a2
print(f"max |closure - grid|/grid = {abs(devs).max():.2f} %  (grid error <= {errs.max():.3f} %)")
print(f"runtime {time.perf_counter() - t_start:.1f} s")
