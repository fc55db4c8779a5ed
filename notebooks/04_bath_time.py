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
# # 04 - The bath time $\tau_b$ (paper Figs. 7 and 8)
#
# $\alpha = 0.2$, $m_1 = 0.5$, $m_2 = 5$, $\tau_c = 0.16$, recipe 2, $T_b = 1$, equal
# concentrations; $\tau_b = 1/\beta$ varied. Left: rescaled component pdfs for several $\tau_b$
# (Fig. 7; grid lines, DSMC markers). Right: $T_1/T_2$ against $\tau_b$ (Fig. 8): closure line,
# grid and DSMC points, the power-law fit, and the local exponent
# $k(\tau_b) = d\ln(T_1/T_2)/d\ln\tau_b$ of the closure.
#
# **Paper vs us.** The paper reports nearly Maxwellian pdfs and $T_1 \approx T_2$ for $\tau_b$
# comparable with $\tau_c$, growing non-Gaussianity and a $T_1/T_2$ that decreases "as a power
# law" of $\tau_b$ for larger $\tau_b$. We find the same trends, but $T_1/T_2$ is a power law only
# over about one decade: the local exponent $k$ reaches its extreme, $k \approx -0.20$, at
# $\tau_b \approx 0.6 \approx 4\tau_c$, stays within 20 % of it for $\tau_b$ between about
# 0.2 and 2 (1-12 $\tau_c$), where a fit to the grid points gives $T_1/T_2 \propto
# \tau_b^{-0.20}$, and then decays to zero: at $\tau_b \to \infty$ the ratio saturates at the
# white-noise value ($\approx 0.37$; the bath becomes a pure noise $\propto 1/m_i$ since
# friction no longer matters once $T_i \ll T_b$). Over $\tau_b$ = 10-100 the apparent exponent is
# only $-0.02$ to $-0.07$. Grid and DSMC agree; the closure stays 1-1.5 % above them. A
# power law over a wider range in the paper would have to come from its own DSMC (its
# partner-selection rule and fixed collision probability per particle give species-pair collision
# rates that differ from the Boltzmann ones, and the paper's $\tau_c$ was held fixed as $T_i$
# changed) or from reading a slowly bending curve on a log-log plot.

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~25 s) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "draft"
GRID_TAUB = [0.1, 0.2, 0.3, 0.5, 1, 2, 3, 5, 10, 30, 100, 1000] if FULL else [0.3, 0.5, 1, 3, 10, 100]
DSMC_TAUB = [0.3, 1, 3, 10, 30] if FULL else [1, 10]
PARTICLES = 20_000 if FULL else 4_000
DSMC_TIME_MFT = 3000 if FULL else 400
PDF_TAUB = [0.3, 1, 10, 100]

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check.homogeneous import run as dsmc_run
from kinetic.closure import closure_temperatures
from kinetic.scene import load_scene
from kinetic.methods.grid import solve

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()
base = load_scene("paper_default").with_field("collisions.restitution", 0.2)
TAU_C = base.mean_free_time()


def scene_for(tau_b):
    return base.with_field("bath.rate", 1.0 / tau_b)


taus = np.logspace(-2, 4, 121)
cl = np.array([closure_temperatures(scene_for(t)).temperature_ratio for t in taus])
k_local = np.gradient(np.log(cl), np.log(taus))

grid = {t: solve(scene_for(t), preset=PRESET) for t in sorted(set(GRID_TAUB) | set(PDF_TAUB))}
dsmc = {t: dsmc_run(scene_for(t), particles=PARTICLES, time=max(DSMC_TIME_MFT * TAU_C, 5 * t),
                    seed=400 + i, progress=False) for i, t in enumerate(DSMC_TAUB)}
for t, g in grid.items():
    line = (f"tau_b = {t:7g}: grid {float(g.temperature_ratio):.5f} +- "
            f"{float(g.temperature_ratio_error):.1e}  closure "
            f"{closure_temperatures(scene_for(t)).temperature_ratio:.5f}  a2 {g.a2.values.round(4)}")
    if t in dsmc:
        line += (f"  dsmc {float(dsmc[t].temperature_ratio):.5f} +- "
                 f"{float(dsmc[t].temperature_ratio_stderr):.1e}")
    print(line)

# %% [markdown]
# ## Where is it a power law?
# The range where the closure's local exponent is within 20 % of its extreme value; the power law
# is fitted to the grid points inside it.

# %%
i_ext = int(np.argmin(k_local))
k_ext, tau_ext = k_local[i_ext], taus[i_ext]
inside = k_local <= 0.8 * k_ext
lo_pl, hi_pl = taus[inside].min(), taus[inside].max()
tg = np.array([t for t in GRID_TAUB if lo_pl <= t <= hi_pl])
yg = np.array([float(grid[t].temperature_ratio) for t in tg])
slope, icpt = np.polyfit(np.log(tg), np.log(yg), 1)
print(f"closure: extreme local exponent {k_ext:.3f} at tau_b = {tau_ext:.2f} "
      f"({tau_ext / TAU_C:.1f} tau_c); within 20 %: tau_b in [{lo_pl:.2f}, {hi_pl:.2f}]")
print(f"grid: T1/T2 ~ tau_b^{slope:.3f} over tau_b = {tg.min():g}..{tg.max():g} ({len(tg)} points)")
k_at = {t: float(np.interp(np.log(t), np.log(taus), k_local)) for t in (10, 100, 1000)}
print("closure local exponent at tau_b = 10, 100, 1000:", {t: round(v, 4) for t, v in k_at.items()})
print(f"closure T1/T2 at tau_b = 1e4 (white-noise limit): {cl[-1]:.4f}")

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
w = grid[PDF_TAUB[0]].w_bin.values
axes[0].semilogy(w, np.exp(-w ** 2 / 2) / np.sqrt(2 * np.pi), "k--", lw=1, label="Gaussian")
colors = plt.cm.viridis(np.linspace(0, 0.9, len(PDF_TAUB)))
for c, t in zip(colors, PDF_TAUB):
    for k, ls in enumerate(("-", ":")):
        axes[0].semilogy(w, grid[t].component_pdf.values[k], ls, color=c,
                         label=f"$\\tau_b$ = {t:g}, {grid[t].species.values[k]}")
    if t in dsmc:
        dp = dsmc[t].component_pdf.values[0]
        sel = (w > 0) & (dp > 0)
        axes[0].semilogy(w[sel][::3], dp[sel][::3], "o", ms=3, color=c, mfc="none")
axes[0].set_ylim(1e-8, 1)
axes[0].set_xlim(-6, 6)
axes[0].set_xlabel(r"$w = v_x/\sqrt{T_i/m_i}$")
axes[0].set_ylabel("pdf (unit variance)")
axes[0].set_title(r"Fig. 7: $\alpha = 0.2$, $m$ = 0.5/5 (markers: DSMC, light)")
axes[0].legend(fontsize=6)
ax = axes[1]
ax.loglog(taus, cl, "k-", lw=1, label="closure")
ax.errorbar(list(grid), [float(g.temperature_ratio) for g in grid.values()],
            yerr=[float(g.temperature_ratio_error) for g in grid.values()], fmt="o", label="grid")
ax.errorbar(list(dsmc), [float(d.temperature_ratio) for d in dsmc.values()],
            yerr=[float(d.temperature_ratio_stderr) for d in dsmc.values()], fmt="s", mfc="w",
            label="DSMC")
tt = np.logspace(np.log10(lo_pl), np.log10(hi_pl), 10)
ax.loglog(tt, np.exp(icpt) * tt ** slope * 1.05, "r-", lw=3, alpha=0.5,
          label=f"fit $\\propto\\tau_b^{{{slope:.3f}}}$ (shifted 5 %)")
ax.axvline(TAU_C, color="0.6", ls=":", lw=1)
ax.set_xlabel(r"$\tau_b$")
ax.set_ylabel("$T_1/T_2$")
ax.set_title("Fig. 8")
ax.legend(fontsize=8)
axes[2].semilogx(taus, k_local, "k-")
axes[2].axhspan(0.8 * k_ext, k_ext, color="r", alpha=0.15, label="within 20 % of the extreme")
axes[2].axvline(TAU_C, color="0.6", ls=":", lw=1, label=r"$\tau_c$")
axes[2].set_xlabel(r"$\tau_b$")
axes[2].set_ylabel(r"local exponent $d\ln(T_1/T_2)/d\ln\tau_b$ (closure)")
axes[2].legend(fontsize=8)
fig.tight_layout()
fig.savefig(FIG_DIR / "04_bath_time.png", dpi=110)

# %% [markdown]
# ## Checks

# %%
assert all(int(g.status) == 0 for g in grid.values())
for t, d in dsmc.items():                      # grid and DSMC: same equation, within 4 sigma
    g = grid[t]
    z = (float(d.temperature_ratio) - float(g.temperature_ratio)) / np.hypot(
        float(d.temperature_ratio_stderr), float(g.temperature_ratio_error))
    assert abs(z) < 4, (t, z)
assert -0.23 < k_ext < -0.17, k_ext             # extreme local exponent about -0.20
assert 2 < tau_ext / TAU_C < 8, tau_ext         # ... at a few mean free times
assert 5 < hi_pl / lo_pl < 20, (lo_pl, hi_pl)   # a power law over one decade only
assert len(tg) >= 2 and -0.23 < slope < -0.15, slope
assert abs(k_at[100]) < 0.03 and abs(k_at[1000]) < 0.006, k_at   # saturation
g_ratios = np.array([float(grid[t].temperature_ratio) for t in sorted(grid)])
assert np.all(np.diff(g_ratios) < 0)            # monotonic decrease in tau_b
assert abs(float(grid[100].temperature_ratio) - cl[-1]) < 0.02   # close to the saturation value
# the pdfs: Gaussian-like at short tau_b, overpopulated at long tau_b (light species, w = 4)
iw = int(np.argmin(abs(w - 4.05)))
p4 = {t: grid[t].component_pdf.values[0, iw] / (np.exp(-w[iw] ** 2 / 2) / np.sqrt(2 * np.pi))
      for t in PDF_TAUB}
print("light species, pdf/Gaussian at w = 4:", {t: round(float(v), 2) for t, v in p4.items()})
assert p4[0.3] < p4[10] < p4[100] and p4[0.3] < 4, p4
print(f"runtime {time.perf_counter() - t_start:.1f} s")
