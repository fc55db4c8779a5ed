# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 09 - Anisotropic states: a per-axis bath, mobility and the Einstein ratio
#
# The Cartesian grid solver (`kinetic.anisotropic`, chosen by `kinetic run` for scenes with a
# bath temperature per axis or a force; docs/physics.md, "Anisotropy") against the homogeneous
# DSMC (`dsmc_check`), on the masses and bath of `paper_default` ($m = 0.5$ and $5$, recipe 2,
# $\beta = 0.1$, $\tau_c = 0.16$, 2-D):
#
# 1. **An anisotropic bath**, $T_b = \mathrm{diag}(1.5, 0.5)$: temperatures per axis, $a_2$, the
#    2-D pdf and its marginals.
# 2. **A species pulled by a force** against the bath friction: its mobility $u/F$ on the grid,
#    from the closure's Maxwellian mutual friction and from the DSMC.
# 3. **The Einstein ratio** $E_i = \mu_i T_i / D_i^{self}$, with the self-diffusion from the
#    Green-Kubo integral of the DSMC velocity autocorrelation (`dsmc_check.diffusion`) and the
#    mobility of a *tagged* particle (each species split into halves pulled by $\pm F$: the gas is
#    not dragged along). $E = 1$ in the elastic gas.
# 4. **Isotropisation of an anisotropic start** (`kinetic.anisotropic_relax`).
#
# **Small mode** (CI) uses the `draft` grid preset for the two-species solves and `quick` for
# the four-species ones of section 3, few particles and short runs; **full mode** `draft`
# throughout and the run lengths of tests/benchmarks/einstein_ratio.py. The relaxation of
# section 4 runs on the relaxation's `quick` preset in both modes (see there).

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI) or "full"
FULL = SIZE == "full"
PRESET = "draft"                               # two species (sections 1, 2)
RELAX_PRESET = "quick"                         # the relaxation of section 4 (see there)
HALVES_PRESET = "draft" if FULL else "quick"   # four species (section 3)
PARTICLES = 20_000 if FULL else 2_000
TIME = 300.0 if FULL else 200.0
SNAPSHOT_PARTICLES = 100_000 if FULL else 20_000
ALPHAS = [1.0, 0.9, 0.7, 0.5, 0.2] if FULL else [1.0, 0.5]
GK_PARTICLES, GK_TIME = (2000, 2000.0) if FULL else (1000, 500.0)
MOB_PARTICLES, MOB_TIME = (4000, 4000.0) if FULL else (2000, 1000.0)

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check import diffusion, homogeneous
from dsmc_check.sampling import initial_temperatures, simulate
from dsmc_check.system import system_from_scene
from kinetic import anisotropic as an
from kinetic.dataset import COMPONENT_EDGES
from kinetic.scene import load_scene

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()
BASE = load_scene("paper_default")

# %% [markdown]
# ## 1. Anisotropic bath
# Grid and DSMC on the same scene; the DSMC errors are its batch means, the grid's the
# Richardson and quadrature estimates. The DSMC marginals come from one snapshot of a larger
# system (`dsmc_check.sampling.simulate` returns the final velocities).

# %%
aniso = BASE.with_fields({"bath.temperature": [1.5, 0.5]})
g_an = an.solve(aniso, PRESET)
d_an = homogeneous.run(aniso, particles=PARTICLES, time=TIME, seed=3, progress=False)
rows = []
for v in ("temperature_axis", "a2"):
    g, ge = g_an[v].values, g_an[v + "_error"].values
    d, de = d_an[v].values, d_an[v + "_stderr"].values
    z = (g - d) / np.hypot(ge, de)
    rows.append(z)
    print(f"{v:17s} grid {np.round(g, 4).tolist()}  dsmc {np.round(d, 4).tolist()} "
          f"+- {np.round(de, 4).tolist()}  z {np.round(z, 2).tolist()}")
assert np.all(np.abs(np.concatenate([np.ravel(z) for z in rows])) < 4), rows
# the bath's anisotropy survives the collisions, weakened: T_x > T_y, both between 0.5 and 1.5
tx, ty = g_an.temperature_axis.values[:, 0], g_an.temperature_axis.values[:, 1]
assert np.all(tx > ty)

# %%
snap_sys = system_from_scene(aniso, SNAPSHOT_PARTICLES)
snap = simulate(snap_sys, 60.0, 5.0, 11, initial_temperatures(aniso))["velocities"]
centres = 0.5 * (COMPONENT_EDGES[1:] + COMPONENT_EDGES[:-1])
fig, ax = plt.subplots(2, 3, figsize=(15, 9))
for i, name in enumerate(aniso.names):
    vx, vy = g_an.v_x.values[i], g_an.v_y.values[i]
    f = g_an.f2d.values[i]
    ax[i, 0].contour(vx, vy, np.log10(np.maximum(f.T, 1e-300)), levels=np.arange(-8, 1))
    ax[i, 0].set_title(f"{name}: log10 f(v_x, v_y) (grid)")
    ax[i, 0].set_xlabel("v_x")
    ax[i, 0].set_ylabel("v_y")
    ax[i, 0].set_aspect("equal")
    w = snap[snap_sys.offsets[i]:snap_sys.offsets[i + 1]]
    for k, (axis, col) in enumerate((("x", "C0"), ("y", "C3"))):
        wk = (w[:, k] - w[:, k].mean()) / w[:, k].std()
        h, _ = np.histogram(wk, bins=COMPONENT_EDGES, density=True)
        for j, plot in ((1, ax[i, 1].plot), (2, ax[i, 2].semilogy)):
            plot(centres, g_an.marginal_pdf.values[i, k], col + "-", label=f"grid, {axis}")
            plot(centres, h, col + ".", label=f"DSMC snapshot, {axis}")
    ax[i, 1].set_xlim(-3, 3)
    ax[i, 2].set_xlim(-6, 6)
    ax[i, 2].set_ylim(1e-7, 1)
    ax[i, 1].set_title(f"{name}: marginals in (v_k - u_k)/sqrt(T_k/m) (core)")
    ax[i, 2].set_title(f"{name}: marginals (tails)")
    ax[i, 1].legend()
fig.tight_layout()
fig.savefig(FIG_DIR / "09_anisotropic_pdfs.png", dpi=110)

# %% [markdown]
# ## 2. Mobility of a forced species
# A small force $F = (0.05, 0)$ on the light species. Its drift is resisted by the bath and by the
# heavy species only (collisions among the light particles conserve their momentum), and it drags
# the heavy species along. The closure: Maxwellians with small drifts,
# `kinetic.anisotropic.closure_mobility`.

# %%
F = 0.05
forced = BASE.with_fields({"species[0].force": [F, 0.0]})
g_f = an.solve(forced, PRESET)
d_f = homogeneous.run(forced, particles=PARTICLES, time=TIME, seed=4, progress=False)
M = an.closure_mobility(BASE, temperatures=g_f.temperature.values)
u_g, u_ge = g_f.drift_velocity.values[:, 0], g_f.drift_velocity_error.values[:, 0]
u_d, u_de = d_f.drift_velocity.values[:, 0], d_f.drift_velocity_stderr.values[:, 0]
print(f"mobility of the light species: grid {u_g[0] / F:.4f} +- {u_ge[0] / F:.4f}, closure "
      f"{M[0, 0]:.4f}, DSMC {u_d[0] / F:.4f} +- {u_de[0] / F:.4f}")
print(f"drag on the heavy species u_2/F: grid {u_g[1] / F:.4f}, closure {M[1, 0]:.4f}, DSMC "
      f"{u_d[1] / F:.4f} +- {u_de[1] / F:.4f}")
assert abs(u_g[0] / F / M[0, 0] - 1) < 0.1
assert np.all(np.abs(u_g - u_d) < 4 * np.hypot(u_ge, u_de))

# %% [markdown]
# ## 3. The Einstein ratio
# `dsmc_check.diffusion.einstein_row` per restitution: $D_i^{self}$ and $T_i$ from the DSMC VACF
# (batch-means errors), the tagged mobility on the grid at two small forces (their ratio checks
# linearity), in the DSMC at the larger one, and from the closure. The force-driven species
# mobility of section 2 is about ten times the tagged one: the Einstein relation is about a
# tagged particle.

# %%
table = {}
for a in ALPHAS:
    sc = BASE.with_fields({"collisions.restitution": a})
    table[a] = diffusion.einstein_row(sc, preset=HALVES_PRESET, particles=GK_PARTICLES,
                                      time=GK_TIME,
                                      mobility_particles=MOB_PARTICLES, mobility_time=MOB_TIME)
print("alpha species  T_i      D_self            mu_grid           mu_dsmc           "
      "E_grid          E_dsmc          E_closure")
for a, r in table.items():
    for i, name in enumerate(BASE.names):
        print(f"{a:4.2f}  {name:6s} {r['temperature'][0][i]:.4f}  "
              f"{r['diffusion'][0][i]:.4f}+-{r['diffusion'][1][i]:.4f}  "
              f"{r['grid'][0][0][i]:.4f}+-{r['grid'][0][1][i]:.4f}  "
              f"{r['dsmc'][0][i]:.4f}+-{r['dsmc'][1][i]:.4f}  "
              f"{r['E_grid'][0][i]:.3f}+-{r['E_grid'][1][i]:.3f}  "
              f"{r['E_dsmc'][0][i]:.3f}+-{r['E_dsmc'][1][i]:.3f}  {r['E_closure'][0][i]:.3f}")
e, ee = table[1.0]["E_grid"]
assert np.all(np.abs(e - 1) < 3.5 * ee) and np.all(ee < 0.06), (e, ee)
for r in table.values():
    md, mde = r["dsmc"]
    g, ge = r["grid"][1]
    assert np.all(np.abs(md - g) < 4 * np.hypot(mde, ge)), (md, g)

# %%
fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
a_ = np.array(ALPHAS)
for i, name in enumerate(BASE.names):
    eg = np.array([table[a]["E_grid"][0][i] for a in ALPHAS])
    egs = np.array([table[a]["E_grid"][1][i] for a in ALPHAS])
    ed = np.array([table[a]["E_dsmc"][0][i] for a in ALPHAS])
    eds = np.array([table[a]["E_dsmc"][1][i] for a in ALPHAS])
    ax[0].errorbar(a_, eg, egs, fmt="o-", color=f"C{i}", capsize=3, label=f"{name}: grid mu")
    ax[0].errorbar(a_ + 0.01, ed, eds, fmt="s", color=f"C{i}", mfc="none", capsize=3,
                   label=f"{name}: DSMC mu")
    ax[0].plot(a_, [table[a]["E_closure"][0][i] for a in ALPHAS], ":", color=f"C{i}",
               label=f"{name}: closure mu")
ax[0].axhline(1.0, color="k", lw=0.8)
ax[0].set_xlabel("alpha")
ax[0].set_ylabel("E = mu T / D_self")
ax[0].legend(fontsize=7)
ax[0].set_title("Einstein ratio")
for k, a in enumerate(sorted({ALPHAS[0], ALPHAS[-1]})):
    r = table[a]["diffusion_result"]
    for i, name in enumerate(BASE.names):
        ax[1 + k].plot(r.lag, r.vacf[i] / r.vacf[i][0], color=f"C{i}", label=name)
    ax[1 + k].set_xlim(0, r.lag[-1] / 3)
    ax[1 + k].axhline(0.0, color="k", lw=0.5)
    ax[1 + k].set_xlabel("t")
    ax[1 + k].set_title(f"VACF <v(0).v(t)> / <v^2>, alpha = {a}")
    ax[1 + k].legend()
fig.tight_layout()
fig.savefig(FIG_DIR / "09_anisotropic.png", dpi=110)

# %% [markdown]
# ## 4. Isotropisation of an anisotropic start
# `kinetic relax` on the Cartesian grids (`kinetic.anisotropic_relax`): both species start with
# $T_x = 1.6\,T_i$, $T_y = 0.6\,T_i$ ($T_i$ the steady temperatures) in the isotropic bath of
# `paper_default`; the collisions isotropise within a few collision times while the
# temperatures relax to their steady values.
#
# Grid: the relaxation's `quick` preset in both modes (16 x 16 nodes per species, 6.5 thermal
# speeds, the quick quadrature; about 20 s CPU to $t = 3$), not `PRESET`: the finer presets
# were measured on this start over shorter runs only, at 5-10 times the cost
# (`draft-direct` 100 s CPU to $t = 1$, `draft` 50 s to $t = 0.3$). The run needs the relaxation's low cap of the extrapolated $\ln f$ beyond
# the grid (`anisotropic_relax.RelaxGrid`; with the steady solver's cap the steps collapse at
# $t = 0$ as the far tail fills). That cap changes the discrete equation beyond the grid's
# edges, so the end at $t = 3$ is not exactly the steady solver's state on these grids.

# %%
try:
    import kinetic.anisotropic_relax as arx
except ImportError as exc:
    arx = None
    print(f"skipped: the isotropisation section needs kinetic.anisotropic_relax ({exc})")
if arx is not None:
    t_ss = g_f.temperature.values                 # the steady temperatures (force is small)
    start = BASE.with_fields({"initial.axis_temperatures": [[1.6 * t, 0.6 * t] for t in t_ss]})
    times = np.linspace(0.0, 3.0, 31)
    t_relax = time.process_time()
    rel = arx.relax(start, 3.0, output_times=times, preset=RELAX_PRESET)
    print(f"relaxation ({RELAX_PRESET}): {rel.attrs['message']}, "
          f"{time.process_time() - t_relax:.0f} s CPU")
    assert int(rel.status) == 0 and rel.t.size == times.size, rel.attrs["message"]
    Tax = rel.temperature_axis_t.values          # (t, species, axis)
    aniso_t = np.abs(Tax[..., 0] - Tax[..., 1])
    print("T_x - T_y at t = 0, 0.5, 3:", np.round(aniso_t[[0, 5, -1]], 4).tolist())
    assert np.all(aniso_t[-1] < 0.05 * aniso_t[0])
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, name in enumerate(BASE.names):
        ax.plot(rel.t, Tax[:, i, 0], "-", color=f"C{i}", label=f"{name}: T_x")
        ax.plot(rel.t, Tax[:, i, 1], "--", color=f"C{i}", label=f"{name}: T_y")
    ax.set_xlabel("t")
    ax.set_ylabel("T_i,k")
    ax.legend()
    fig.tight_layout()
    fig.savefig(FIG_DIR / "09_isotropisation.png", dpi=110)
print(f"notebook run time {time.perf_counter() - t_start:.0f} s")
