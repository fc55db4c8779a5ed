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
# # 02 - $T_1/T_2$ at the paper's DSMC parameters (paper Figs. 3 and 4)
#
# 2-D mixture, $N_1 = N_2$ (equal concentrations), $T_b = 1$, recipe 2 with $\tau_b = 1/\beta = 10$,
# mean free time $\tau_c = 0.16$ at $T_b$ (densities scaled to it), $m_1 = 0.5$ fixed, common
# restitution $\alpha$. Left: $T_1/T_2$ against $m_2/m_1$ (Fig. 3); right: against $\alpha$
# (Fig. 4). Lines: Maxwellian closure; circles: grid solver; squares: our DSMC (continuous-time,
# same Boltzmann equation), all three from `kinetic.compare`.
#
# **Paper vs us.** The paper's DSMC found $T_1 \ne T_2$, "in agreement with the analytical
# predictions" of the closure, a ratio "very sensitive to the mass ratio and much less to the
# restitution coefficient". We find the same qualitative picture: $T_1/T_2$ falls from 1 at
# $m_2 = m_1$ to about 0.48 at $m_2/m_1 = 10$ ($\alpha = 0.5$). Grid and our DSMC agree within
# their error bars (|z| < 4 asserted, typically |z| ~ 1), which they must: both solve the same
# Boltzmann equation; the closure sits 0.3-1.5 % above them for $\alpha \le 0.5$ (the closure error of
# notebook 01). "Much less sensitive to $\alpha$" holds only in part: at $m_2/m_1 = 10$ the ratio
# still moves from about 0.41 ($\alpha = 0.2$) to 0.77 ($\alpha = 0.9$), less than the factor of
# two across the mass ratios. Quantitative differences from the paper's DSMC are expected: its
# collision partners were picked within a radius $r_B$ with probability proportional to the
# relative speed and a fixed per-particle collision probability $\Delta t/\tau_c$, which is not
# the species-resolved Boltzmann collision rate (cross-collision frequencies scale with
# $\langle|g_{ij}|\rangle$ and $\sigma_{ij}$), so its effective $\tau_c$ per species pair - and
# with it $T_1/T_2$ - differs from ours; and $N = 1000$ particles with a finite time step add
# bias. The paper printed no numbers to compare with beyond the curves' trends.

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~20 s) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "draft"
PARTICLES = 20_000 if FULL else 4_000
DSMC_TIME_MFT = 2000 if FULL else 1200         # simulated time in mean free times tau_c
FIG3_ALPHAS = [0.2, 0.5, 0.8] if FULL else [0.5]
FIG3_M2M1 = [1, 2, 4, 6, 8, 10] if FULL else [2, 10]
FIG4_M2M1 = [2, 10] if FULL else [10]
FIG4_ALPHAS = [0.2, 0.35, 0.5, 0.65, 0.8, 0.95] if FULL else [0.2, 0.5, 0.8]

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from kinetic.closure import closure_temperatures
from kinetic.compare import compare
from kinetic.scene import load_scene

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()

base = load_scene("paper_default")     # recipe 2, tau_b = 10, tau_c = 0.16, m 0.5/5, alpha 0.5
TAU_C = base.mean_free_time()
assert abs(TAU_C - 0.16) < 1e-12


def scene_for(m2m1, alpha):
    return base.with_fields({"mass_ratio": 1.0 / m2m1, "collisions.restitution": alpha})


def closure_ratio(m2m1, alpha):
    return closure_temperatures(scene_for(m2m1, alpha)).temperature_ratio


# %%
results = {}


def point(m2m1, alpha, seed):
    key = (float(m2m1), float(alpha))
    if key not in results:
        ds = compare(scene_for(m2m1, alpha), preset=PRESET, particles=PARTICLES,
                     time=DSMC_TIME_MFT * TAU_C, seed=seed)
        results[key] = ds
    return results[key]


seed = 100
for a in FIG3_ALPHAS:
    for x in FIG3_M2M1:
        point(x, a, seed := seed + 1)
for x in FIG4_M2M1:
    for a in FIG4_ALPHAS:
        point(x, a, seed := seed + 1)


def val(ds, method, name="temperature_ratio"):
    return (float(ds[name].sel({"method": method})), float(ds[name + "_stderr"].sel({"method": method})))


print(f"{'m2/m1':>6} {'alpha':>6} {'closure':>9} {'grid':>18} {'dsmc':>18} {'z':>6} {'dev %':>6}")
for (x, a), ds in sorted(results.items()):
    g, ge = val(ds, "grid")
    d, de = val(ds, "dsmc")
    c = float(ds.temperature_ratio.sel({"method": "closure"}))
    print(f"{x:6.1f} {a:6.2f} {c:9.5f} {g:9.5f} +- {ge:.1e} {d:9.5f} +- {de:.1e} "
          f"{float(ds.temperature_ratio_z):6.2f} {100 * (c - g) / g:6.2f}")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
xs = np.linspace(1, 10, 37)
colors = plt.cm.plasma(np.linspace(0, 0.8, max(len(FIG3_ALPHAS), len(FIG4_M2M1)) + 1))
ax = axes[0]
for c, a in zip(colors, FIG3_ALPHAS):
    ax.plot(xs, [closure_ratio(x, a) for x in xs], color=c, label=f"closure, $\\alpha$ = {a:g}")
    for (x, aa), ds in results.items():
        if aa == a and x in FIG3_M2M1:
            ax.errorbar(x, *val(ds, "grid"), fmt="o", color=c, mec="k")
            ax.errorbar(x + 0.12, *val(ds, "dsmc"), fmt="s", color=c, mfc="w")
ax.plot([], [], "ko", label="grid")
ax.plot([], [], "ks", mfc="w", label="DSMC")
ax.set_xlabel("$m_2/m_1$")
ax.set_ylabel("$T_1/T_2$")
ax.set_title(r"Fig. 3: $\tau_b = 10$, $\tau_c = 0.16$, recipe 2")
ax.legend(fontsize=8)
ax = axes[1]
al = np.linspace(0.1, 1.0, 37)
for c, x in zip(colors, FIG4_M2M1):
    ax.plot(al, [closure_ratio(x, a) for a in al], color=c,
            label=f"closure, $m_1/m_2$ = {1 / x:g}")
    for (xx, a), ds in results.items():
        if xx == x and a in FIG4_ALPHAS:
            ax.errorbar(a, *val(ds, "grid"), fmt="o", color=c, mec="k")
            ax.errorbar(a + 0.01, *val(ds, "dsmc"), fmt="s", color=c, mfc="w")
ax.set_xlabel(r"restitution $\alpha$")
ax.set_ylabel("$T_1/T_2$")
ax.set_title("Fig. 4")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(FIG_DIR / "02_paper_dsmc_parameters.png", dpi=110)

# %% [markdown]
# ## Checks
# Grid and DSMC solve the same equation: they must agree within the combined error bars. The
# closure is close but measurably above both at strong inelasticity.

# %%
z = np.array([float(ds.temperature_ratio_z) for ds in results.values()])
assert all(int(ds.status.sel({"method": m})) in (0,) for ds in results.values() for m in ("grid",))
assert np.all(np.isfinite(z)) and np.all(np.abs(z) < 4), z      # grid vs DSMC within 4 sigma
for (x, a), ds in results.items():
    g, ge = val(ds, "grid")
    d, de = val(ds, "dsmc")
    assert de < 0.01 and ge < 0.003, (x, a, ge, de)              # error bars are informative
    c = float(ds.temperature_ratio.sel({"method": "closure"}))
    assert abs(c - g) / g < 0.03, (x, a, c, g)                   # closure within 3 %
    if a <= 0.5 and x != 1.0:                                   # (equal masses: T1 = T2 exactly)
        assert c > g + 2 * ge, (x, a, c, g, ge)                  # ... but above the grid
g10 = val(results[10.0, 0.5], "grid")[0]
assert abs(g10 - 0.4802) < 0.003, g10                          # value at the paper_default scene
assert val(results[2.0, 0.5], "grid")[0] > g10                 # T1/T2 falls with m2/m1
span_mass = closure_ratio(1, 0.5) / closure_ratio(10, 0.5)
span_alpha = closure_ratio(10, 0.9) / closure_ratio(10, 0.2)
print(f"T1/T2 at m2/m1 = 10, alpha = 0.5: grid {g10:.4f}; max |z| = {abs(z).max():.2f}")
print(f"closure: factor {span_mass:.2f} across m2/m1 = 1..10 (alpha 0.5), "
      f"{span_alpha:.2f} across alpha = 0.2..0.9 (m2/m1 = 10)")
assert span_mass > span_alpha
print(f"runtime {time.perf_counter() - t_start:.1f} s")
