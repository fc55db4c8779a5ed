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
# # 08 - Relaxation in time and the freely cooling state
#
# Three questions beyond the driven steady state, all on the radial grids:
#
# 1. **Temperature relaxation** of a driven inelastic mixture from a two-temperature start,
#    grid (`kinetic.relaxation.relax`, BDF with the exact Jacobian in ln f) against the DSMC
#    averaged over seeds (`dsmc_check.relaxation.relax_dsmc`), on one plot.
# 2. **Haff's law** of an undriven gas, $T(t) = T_0/(1 + t/t_0)^2$, $t_0 = 2/\zeta(T_0)$, from the
#    relaxation in the cooling frame.
# 3. **The homogeneous cooling state** (`kinetic.cooling.solve_hcs`): $a_2$ against the first
#    Sonine value of van Noije & Ernst (1998), and the exponential tail $f \sim e^{-A c}$,
#    $A = 2 B_1/\zeta^*$.

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "quick"
SEEDS = 16 if FULL else 4
PARTICLES = 20_000 if FULL else 2_000
ALPHAS = [0.5, 0.6, 0.7, 0.8, 0.9] if FULL else [0.8]

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check.relaxation import relax_dsmc
from kinetic.cooling import solve_hcs
from kinetic.relaxation import relax
from kinetic.scene import Scene

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()


def mixture(recipe=2, alpha=0.5, masses=(1.0, 2.0), d=2):
    bath = {"recipe": recipe, "temperature": 1.0}
    if recipe == 2:
        bath["rate"] = 1.0
    return Scene.from_dict({
        "name": "nb08", "system": {"dimension": d, "collision_time": 0.5},
        "collisions": {"restitution": alpha}, "bath": bath,
        "species": [{"name": f"s{k}", "mass": m, "diameter": 1.0, "density": 0.5}
                    for k, m in enumerate(masses)]})


# %% [markdown]
# ## 1. Temperature relaxation: grid against DSMC

# %%
scene = mixture()
start = [2.0, 0.5]
dsmc = relax_dsmc(scene, 2.0, 0.25, seeds=SEEDS, particles=PARTICLES, initial=start)
grid = relax(scene, 2.0, output_times=np.concatenate([[0.0], dsmc.t.values]), preset=PRESET,
             initial=start)
Tg = grid.temperature_t.sel(t=dsmc.t.values).values
z = (Tg - dsmc.temperature_t.values) / dsmc.temperature_t_stderr.values
print("t     grid T_i            DSMC T_i +- stderr           z")
for k, t in enumerate(dsmc.t.values):
    print(f"{t:4.2f}  {Tg[k].round(4)}  {dsmc.temperature_t.values[k].round(4)} +- "
          f"{dsmc.temperature_t_stderr.values[k].round(4)}  {z[k].round(2)}")
assert np.abs(z).max() < 4.0, z
fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
for i in range(2):
    ax[0].plot(grid.t, grid.temperature_t[:, i], f"C{i}-", label=f"grid, species {i + 1}")
    ax[0].errorbar(dsmc.t, dsmc.temperature_t[:, i], dsmc.temperature_t_stderr[:, i], fmt=f"C{i}s",
                   ms=3, mfc="none", label=f"DSMC ({SEEDS} seeds)")
ax[0].set(xlabel="t", ylabel="T_i / T_b", title="relaxation from T = (2, 0.5)")
ax[0].legend(fontsize=7)

# %% [markdown]
# ## 2. Haff's law
# The late-time $\zeta(t)/\sqrt{T(t)}$ is constant (the HCS value) and $T$ decays as
# $(1 + (t - t_1)/t_0)^{-2}$ with $t_0 = 2/\zeta(T_1)$.

# %%
one = Scene.from_dict({"name": "haff", "system": {"dimension": 2},
                       "collisions": {"restitution": 0.8},
                       "bath": {"recipe": "none", "temperature": 1.0},
                       "species": [{"name": "g", "mass": 1.0, "diameter": 1.0, "density": 0.5}]})
times = np.linspace(0.0, 100.0, 21)
haff = relax(one, 100.0, output_times=times, preset=PRESET)
T = haff.temperature_t.values[:, 0]
k = haff.frame_cooling_rate_t.values / np.sqrt(T)
late = times >= 50
t1, T1, kl = times[late][0], T[late][0], k[late].mean()
t0 = 2.0 / (kl * np.sqrt(T1))
print(f"zeta/sqrt(T) at late times: {kl:.6f}, relative spread {np.ptp(k[late]) / kl:.1e}")
print(f"max |T / Haff - 1| for t >= 50: "
      f"{np.abs(T[late] / (T1 / (1 + (times[late] - t1) / t0) ** 2) - 1).max():.1e}")
ax[1].loglog(times[1:], T[1:], "C0-", label="grid relaxation")
ax[1].loglog(times[1:], T1 / (1 + (times[1:] - t1) / t0) ** 2, "k:", label="Haff, t0 = 2/zeta")
ax[1].set(xlabel="t", ylabel="T / T_b", title="free cooling, alpha = 0.8")
ax[1].legend(fontsize=7)

# %% [markdown]
# ## 3. The homogeneous cooling state: $a_2$ and the tail

# %%
def sonine(d, a):
    return 16 * (1 - a) * (1 - 2 * a * a) / (9 + 24 * d + (8 * d - 41) * a + 30 * a * a * (1 - a))


rows = []
for d in (2, 3):
    for a in ALPHAS:
        s = one.with_field("collisions.restitution", a).with_field("system.dimension", d)
        h = solve_hcs(s, preset=PRESET)
        rows.append((d, a, float(h.a2[0]), float(h.a2_error[0]), sonine(d, a),
                     float(h.reduced_cooling_rate[0]), float(h.tail_slope_local[0]),
                     float(h.tail_slope_predicted[0]), h))
        print(f"d = {d}, alpha = {a}: a2 = {rows[-1][2]:.5f} +- {rows[-1][3]:.1e}  first Sonine "
              f"{rows[-1][4]:.5f}  zeta* = {rows[-1][5]:.4f}  tail slope at the grid end "
              f"{rows[-1][6]:.3f}, 2 B_1/zeta* = {rows[-1][7]:.3f}")
        assert abs(rows[-1][6] / rows[-1][7] - 1) < 0.05
h = rows[0][-1]
c = h.c.values[0]
ax[2].semilogy(c, h.f.values[0], "C0-", label=f"HCS grid, d = 2, alpha = {ALPHAS[0]}")
A = float(h.tail_slope_predicted[0])
ax[2].semilogy(c, h.f.values[0][-1] * np.exp(-A * (c - c[-1])), "k:", label="exp(-A c)")
ax[2].semilogy(c, np.exp(-c ** 2) / np.pi, "C3--", label="Maxwellian")
ax[2].set(xlabel="c", ylabel="f(c)", title="HCS tail", ylim=(1e-25, 1))
ax[2].legend(fontsize=7)
fig.tight_layout()
fig.savefig(FIG_DIR / "08_relaxation_and_cooling.png", dpi=120)
print(f"notebook time {time.perf_counter() - t_start:.0f} s")
