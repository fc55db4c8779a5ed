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
# # 07 - Gravity and a vibrating bottom wall (the paper's Sec. IV, Figs. 10-12)
#
# A binary mixture ($m$ = 0.5 and 2, the captions' masses; the text's $m_1 = m_2/2 = 1/4$
# contradicts them) of $N_1 = N_2 = 100$ disks in a vertical box $L_x = L_y = \sqrt{200}$,
# periodic in $x$, gravity $g = 1$ along $-y$, an elastic top wall and energy only from the
# bottom wall: thermal ($T_w = 20$, mass-aware by default) or harmonic
# ($Y_w = A\sin\omega t$, $A = 1$, $\alpha = \alpha_w = 0.9$). DSMC of
# `dsmc_check.spatial.walled_driver` (exact parabolas and wall collisions, Strang splitting with
# cell collisions), with both collision rules: the Boltzmann hard-sphere kernel and the paper's
# fixed-rate rule ($\tau_c = 0.16$ taken from Sec. III B, Sec. IV gives none; $r_B$ = 2 mean
# spacings).
#
# Panels: (a) exact check, elastic equilibrium against the barometric law
# $n_i \propto e^{-m_i g y/T_w}$ and $T_i = T_w$; (b) density and (c) temperature profiles of
# the thermal-wall mixture; (d) $T_1(y)/T_2(y)$; (e) rescaled $v_x$ pdfs in height strips
# (Fig. 12); (f) total density for several $\omega$ (Fig. 11).
#
# **Paper vs us.** $T_1/T_2$ is nearly constant with height for both rules, as the paper says.
# The hard-sphere rule at the paper's density collapses the inelastic gas into a floor layer
# whose area fraction $n\pi\sigma^2/4$ far exceeds close packing (a DSMC has no excluded volume:
# there it is not a faithful model of disks); the fixed-rate rule caps the collision rate and
# gives a density maximum above the floor as in the paper's inset. The maximum rises with
# $\omega$ (harmonic wall).

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~1 min) or "full"
FULL = SIZE == "full"
PARTICLES = 2000 if FULL else 600
TIME = 240.0 if FULL else 30.0
BURN = 60.0 if FULL else 20.0
OMEGAS = [2, 3, 4, 5] if FULL else [2, 4]

# %%
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check.spatial import profiles as P
from dsmc_check.spatial.walled_driver import run_walled
from kinetic.scene import Scene, load_scene

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()


def fixed_rate(scene, tau_c=0.16):
    d = scene.to_dict()
    d["collisions"].update(rule="fixed_rate", collision_time=tau_c)
    return Scene.from_dict(d, name=scene.name + "_fixed_rate")


# %% [markdown]
# ## Exact check: barometric equilibrium (alpha = 1, mass-aware thermal wall, elastic top)

# %%
TW = 4.0
eq_dict = load_scene("paper_wall_thermal").to_dict()
eq_dict["space"]["box"] = [6.0, 10.0]
eq_dict["space"]["bottom_wall"]["temperature"] = TW
eq_dict["collisions"]["restitution"] = 1.0
eq = Scene.from_dict(eq_dict, name="barometric_check")
req = run_walled(eq, particles=max(PARTICLES, 1000), time=6 * TIME, burn_in=10.0, dt=0.02,
                 sample_every=5, bins=10, bin_ratio=2.0, seed=2)
pe = req["profiles"]
ed = pe["edges"]
zs = []
for i, sp in enumerate(eq.species):
    lam = TW / sp.mass
    ref = sp.number * np.diff((1 - np.exp(-ed / lam)) / (1 - np.exp(-ed[-1] / lam))) / (
        eq.space.box[0] * np.diff(ed))
    zs.append((pe["density"][i] - ref) / pe["density_err"][i])
zs = np.concatenate(zs)
zmax = float(np.max(np.abs(zs)))
tpool = [float(np.nansum(pe["density"][i] * np.diff(ed) * pe["temperature"][i])
               / np.nansum(pe["density"][i] * np.diff(ed))) for i in range(2)]
print(f"barometric check: largest |z| of n_i(y) = {zmax:.2f}, mean z^2 = {np.mean(zs ** 2):.2f} "
      f"({req['wall_power'].shape[0]} batches, adequate: {req['batches_adequate']}, tau_int "
      f"{req['tau_int']:.1f}); pooled T_i = {np.round(tpool, 3)} (T_w = {TW})")
# short (small-mode) runs have batches shorter than 10 tau_int: their errors run small
assert zmax < (5.0 if req["batches_adequate"] else 7.0) and np.mean(zs ** 2) < 4.0
assert all(abs(t / TW - 1) < 0.05 for t in tpool)

# %% [markdown]
# ## Thermal wall T_w = 20, alpha = 0.6 (Figs. 10 and 12), both collision rules

# %%
runs = {}
for label, sc in (("hard_sphere", load_scene("paper_wall_thermal")),
                  ("fixed_rate", fixed_rate(load_scene("paper_wall_thermal")))):
    runs[label] = run_walled(sc, particles=PARTICLES, time=TIME, burn_in=BURN, dt=0.02,
                             bins=16, bin_ratio=6.0, seed=3,
                             strips=(0.0, 0.5, 1.5, 3.0, 6.0, math.inf))
for label, r in runs.items():
    pr = r["profiles"]
    pw, ds = r["wall_power"].sum(axis=1), r["dissipation"].sum(axis=1)
    bulk = (pr["centres"] > 0.4) & (pr["centres"] < 4.0)
    print(f"{label}: wall power {pw.mean():.1f}, dissipation {ds.mean():.1f}; T1/T2 over "
          f"0.4 < y < 4: {np.round(pr['ratio'][bulk], 3)}; peak area fraction "
          f"{pr['density'].sum(axis=0).max() * math.pi / 4:.2f}")
    err = math.hypot(pw.std(ddof=1), ds.std(ddof=1)) / math.sqrt(pw.size)
    assert abs(pw.mean() - ds.mean()) < 4 * err + 1e-3 * pw.mean()
    assert np.all(pr["ratio"][bulk] < 1.0)

# %% [markdown]
# ## Harmonic wall A = 1, alpha = alpha_w = 0.9: density maximum against omega (Fig. 11)

# %%
om_runs = {w: run_walled(load_scene(f"paper_wall_harmonic_w{w}"), particles=PARTICLES,
                         time=TIME, burn_in=BURN, dt=0.01, bins=24,
                         bin_ratio=3.0, seed=4) for w in OMEGAS}
peaks = {w: P.density_peak(r["profiles"]["centres"], r["profiles"]["density"].sum(axis=0))
         for w, r in om_runs.items()}
coms = {w: float(r["com"].mean()) for w, r in om_runs.items()}
print("density maximum (box height; the wall's mean position is y = 1):",
      {w: round(y, 2) for w, y in peaks.items()})
print("centre of mass:", {w: round(y, 2) for w, y in coms.items()})
assert coms[OMEGAS[-1]] > coms[OMEGAS[0]]

# %%
fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
a = ax[0, 0]
for i, sp in enumerate(eq.species):
    lam = TW / sp.mass
    y = np.linspace(0, ed[-1], 200)
    norm = sp.number / (eq.space.box[0] * lam * (1 - math.exp(-ed[-1] / lam)))
    a.errorbar(pe["centres"], pe["density"][i], pe["density_err"][i], fmt="o", ms=3,
               label=f"{sp.name} DSMC")
    a.plot(y, norm * np.exp(-y / lam), "k--", lw=0.8)
a.set_yscale("log")
a.set(xlabel="y", ylabel="n_i(y)", title=f"(a) alpha = 1: barometric law (dashed), T_w = {TW}")
a.legend(fontsize=8)
for label, r in runs.items():
    pr = r["profiles"]
    ls = "-" if label == "hard_sphere" else "--"
    for i, nm in enumerate(("m=0.5", "m=2")):
        c = f"C{i}"
        ax[0, 1].plot(pr["centres"], pr["density"][i], ls, color=c, label=f"{nm} {label}")
        ax[0, 2].errorbar(pr["centres"], pr["temperature"][i], pr["temperature_err"][i], fmt=ls,
                          color=c, label=f"{nm} {label}")
    ax[1, 0].errorbar(pr["centres"], pr["ratio"], pr["ratio_err"], fmt="o" + ls, ms=3,
                      label=label)
ax[0, 1].set(xlabel="y", ylabel="n_i(y)", yscale="log", title="(b) thermal wall T_w = 20")
ax[0, 2].set(xlabel="y", ylabel="T_i(y)", title="(c) temperatures")
ax[1, 0].set(xlabel="y", ylabel="T_1/T_2", ylim=(0, 1.2), title="(d) T_1(y)/T_2(y)")
for a in (ax[0, 1], ax[0, 2], ax[1, 0]):
    a.legend(fontsize=7)
r = runs["fixed_rate"]
g = np.linspace(-5, 5, 200)
for s in range(r["pdf"].shape[1]):
    w, f = r["pdf_w"][0, s, 0], r["pdf"][0, s, 0]
    ok = f > 0
    ax[1, 1].semilogy(w[ok], f[ok], ".", ms=3,
                      label=f"y in [{r['strips'][s]:.1f}, {r['strips'][s + 1]:.1f})")
ax[1, 1].semilogy(g, np.exp(-g * g / 2) / math.sqrt(2 * math.pi), "k-", lw=0.8)
ax[1, 1].set(xlabel="v_x / sigma", ylabel="pdf", ylim=(1e-5, 1),
             title="(e) m=0.5, fixed_rate: rescaled v_x pdf in strips")
ax[1, 1].legend(fontsize=7)
for wv, rr in om_runs.items():
    pr = rr["profiles"]
    ax[1, 2].plot(pr["centres"], pr["density"].sum(axis=0), label=f"omega = {wv}")
ax[1, 2].set(xlabel="y (wall mean position 1)", ylabel="n_1 + n_2",
             title="(f) harmonic wall A = 1: density vs omega")
ax[1, 2].legend(fontsize=8)
fig.tight_layout()
fig.savefig(FIG_DIR / "07_gravity_wall.png", dpi=110)
print(f"notebook wall-clock {time.perf_counter() - t_start:.0f} s ({SIZE} mode)")
