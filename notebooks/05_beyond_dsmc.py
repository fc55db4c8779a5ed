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
# # 05 - Beyond DSMC: tails to $f/f_0 = 10^{-20}$ and the accuracy-speed front
#
# The grid solver represents $\ln f$ on radial grids that extend until $f/f(0)$ falls below a
# requested depth, so it resolves tails no particle method can sample (a DSMC with $10^{6}$
# samples per species stops near $10^{-6}$). Scenes: the paper's bath ($\alpha = 0.2$, $m$ =
# 0.5/5, $\tau_c = 0.16$, recipe 2) with $\tau_b = 10$ (the paper's) and a strong bath
# $\tau_b = 0.3$. Left: $-\ln(f/f_0)$ of both species down to $10^{-20}$ and below. Middle:
# two local exponents, $b(c) = d\ln\phi/d\ln c$ (the solver's diagnostic) and the
# offset-free $b'(c) = 1 + d\ln\phi'/d\ln c$, against the large-speed balance of loss and bath
# (docs/physics.md#tails): $D\,u'^2 + \beta v u' = \nu(v)$, $u = \ln f$, whose $b'$ goes from the
# white-noise 3/2 (collisions dominate) to 2 (the bath Gaussian, friction dominates) around
# $v_\times \sim 4 B_1 n\sigma T_b/(\beta m)$. Right: the accuracy-speed front.
#
# **Paper vs us.** The paper's DSMC (1000 particles) saw overpopulated tails down to pdf
# $\sim 10^{-4}$ and could say nothing about their asymptotic form. We find: with $\tau_b = 10$
# the crossover speed is hundreds of thermal speeds away, so out to $f/f_0 = 10^{-20}$ the tail
# is close to the white-noise $\exp(-A c^{3/2})$ ($b' \approx 1.5$-1.6 at $c \sim 10$, the WKB
# balance predicts the same within a few hundredths) - the bath Gaussian is unobservable in
# practice. With $\tau_b = 0.3$ the crossover is within reach and $b'(c)$ of the light species
# visibly climbs from 3/2 towards 2, as predicted. $b(c)$, the usual diagnostic, is biased low
# at moderate $c$ by the bulk (it is 2 at $c \to 0$ and still far from its asymptote at $c = 6$:
# fitted tail exponents over $c$ = 2-6 mean little). Accuracy-speed: the grid solver reaches a
# $T_1/T_2$ error of $10^{-4}$ in about a second; the DSMC's error falls as $t^{-1/2}$ and needs
# orders of magnitude longer for the same accuracy (small mode: grid draft $1.4\times10^{-5}$
# in about 1 s; DSMC extrapolated along $t^{-1/2}$ needs about $10^{4}$ s for that). The grid and our DSMC agree
# wherever DSMC has counts (notebooks 02-04).

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~30 s) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "draft"
TAUB = [0.3, 10.0]
TAIL_DEPTH = 1e-24                      # grid extends until f/f(0) < this
DSMC_LADDER = ([(2_000, 200), (8_000, 500), (20_000, 1000), (50_000, 2000)] if FULL
               else [(2_000, 200), (8_000, 400)])           # (particles, time in tau_c)
GRID_LADDER = ["draft", "standard", "fine"] if FULL else ["draft", "standard"]
REFERENCE = "fine"

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from dsmc_check.homogeneous import run as dsmc_run
from kinetic.scene import angular_b, load_scene
from kinetic.methods.grid import solve

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()
base = load_scene("paper_default").with_field("collisions.restitution", 0.2)
TAU_C = base.mean_free_time()

sols = {t: solve(base.with_field("bath.rate", 1 / t), preset=PRESET, tail_depth=TAIL_DEPTH)
        for t in TAUB}


def curves(sc, ds, k):
    """phi, b, b' of the grid solution and b' of the large-speed balance, on the grid nodes."""
    c = ds.c.values[k]
    lf = np.log(ds.f.values[k])
    lf0 = np.polyval(np.polyfit(c[:3] ** 2, lf[:3], 1), 0.0)
    phi = lf0 - lf
    b = np.gradient(np.log(phi), np.log(c))
    dphi = np.gradient(phi, c)
    bp = 1 + np.gradient(np.log(dphi), np.log(c))
    # large-speed balance (docs/physics.md#tails): u' = -(beta v + sqrt(beta^2 v^2 + 4 D nu)) / (2 D)
    T = ds.temperature.values
    s = np.sqrt(2 * T[k] / sc.masses[k])
    v = c * s
    d = sc.dimension
    nu = sum(sc.densities[j] * sc.sigma[k, j] ** (d - 1) * angular_b(1, d)
             * np.sqrt(v ** 2 + d * T[j] / sc.masses[j]) for j in range(sc.n_species))
    beta, D = sc.friction[k], sc.diffusion[k]
    dphi_w = s * (beta * v + np.sqrt(beta ** 2 * v ** 2 + 4 * D * nu)) / (2 * D)
    bp_w = 1 + np.gradient(np.log(dphi_w), np.log(c))
    v_cross = 4 * angular_b(1, d) * sc.densities.sum() * sc.bath_temperature / (beta * sc.masses[k])
    return dict(c=c, phi=phi, b=b, bp=bp, bp_wkb=bp_w, c_cross=v_cross / s)


tails = {}
for t, ds in sols.items():
    sc = base.with_field("bath.rate", 1 / t)
    for k in range(2):
        tails[t, k] = curves(sc, ds, k)
        cv = tails[t, k]
        print(f"tau_b = {t:g}, {ds.species.values[k]}: status {int(ds.status)}, grid to c = "
              f"{cv['c'].max():.1f}, min f/f0 = {np.exp(-cv['phi'].max()):.1e}, crossover "
              f"c_x ~ {cv['c_cross']:.0f}; b'(c_end) grid {cv['bp'][-3]:.3f}, "
              f"balance {cv['bp_wkb'][-3]:.3f}")

# %% [markdown]
# ## Accuracy-speed front
# Read the team's benchmark table (`tests/benchmarks/speed_accuracy.py` writes
# `notebooks/figures/speed_accuracy_<mode>.csv`) if it exists; otherwise measure a small front
# here: the grid presets and a short DSMC ladder on the paper's scene, errors of $T_1/T_2$ against
# the grid's finest preset.

# %%
front_csv = None
for mode in ("full", "small"):
    p = HERE / "figures" / f"speed_accuracy_{mode}.csv"
    if p.exists():
        front_csv = p
        break
front = []          # (method, label, wall seconds, error of T1/T2)
if front_csv is not None:
    import pandas as pd

    df = pd.read_csv(front_csv)
    df = df[(df["scene"] == "paper_default") & df["method"].isin(["grid", "dsmc"])]
    for _, r in df.iterrows():
        if np.isfinite(r["wall"]) and np.isfinite(r["err_ratio"]) and r["err_ratio"] > 0:
            front.append((r["method"], str(r["label"]), float(r["wall"]), float(r["err_ratio"])))
    print(f"front read from {front_csv.name}: {len(front)} points")
if not front:
    sc = load_scene("paper_default")
    ref = solve(sc, preset=REFERENCE)
    ref_ratio = float(ref.temperature_ratio)
    for p in GRID_LADDER:
        t0 = time.perf_counter()
        g = solve(sc, preset=p)
        wall = time.perf_counter() - t0
        err = abs(float(g.temperature_ratio) - ref_ratio) if p != REFERENCE else float(
            g.temperature_ratio_error)
        front.append(("grid", p, wall, max(err, 1e-12)))
    for i, (n, tm) in enumerate(DSMC_LADDER):
        t0 = time.perf_counter()
        d = dsmc_run(sc, particles=n, time=tm * TAU_C, seed=500 + i, progress=False)
        wall = time.perf_counter() - t0
        front.append(("dsmc", f"N={n}, {tm} tau_c", wall,
                      abs(float(d.temperature_ratio) - ref_ratio)))
        front.append(("dsmc-stderr", f"N={n}, {tm} tau_c", wall,
                      float(d.temperature_ratio_stderr)))
    print(f"front measured inline (reference: preset {REFERENCE}, T1/T2 = {ref_ratio:.6f} +- "
          f"{float(ref.temperature_ratio_error):.1e})")
for row in front:
    print(f"  {row[0]:<12} {row[1]:<22} {row[2]:8.3f} s   |error T1/T2| {row[3]:.1e}")

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4.3))
styles = {0.3: "--", 10.0: "-"}
for (t, k), cv in tails.items():
    col = ("C0", "C3")[k]
    lab = f"$\\tau_b$ = {t:g}, {sols[t].species.values[k]}"
    axes[0].semilogy(cv["c"], np.exp(-cv["phi"]), styles[t], color=col, label=lab)
    e = slice(0, -2)          # one-sided differences at the grid's end: drop the last nodes
    axes[1].plot(cv["c"][e], cv["bp"][e], styles[t], color=col, lw=2, label=f"$b'$ grid, {lab}")
    axes[1].plot(cv["c"][e], cv["bp_wkb"][e], styles[t], color="k", lw=0.8)
    axes[1].plot(cv["c"][e], cv["b"][e], styles[t], color=col, lw=0.8, alpha=0.6)
axes[0].axhline(1e-20, color="0.5", lw=0.8)
axes[0].axhspan(1e-6, 1, color="y", alpha=0.15, label="reach of a DSMC histogram")
axes[0].set_ylim(1e-26, 2)
axes[0].set_xlabel("$c = |v|/\\sqrt{2T_i/m_i}$")
axes[0].set_ylabel("$f(c)/f(0)$")
axes[0].set_title(r"grid solver tails, $\alpha = 0.2$, $m$ = 0.5/5")
axes[0].legend(fontsize=7)
axes[1].axhline(1.5, color="0.5", ls=":", lw=1)
axes[1].axhline(2.0, color="0.5", ls=":", lw=1)
axes[1].set_ylim(1.3, 2.1)
axes[1].set_xlabel("$c$")
axes[1].set_ylabel("local exponent")
axes[1].set_title("thick: $b'$ grid; black: large-$v$ balance; thin: $b$")
axes[1].legend(fontsize=6)
for meth, mk in (("grid", "o-"), ("dsmc", "s-"), ("dsmc-stderr", "s:")):
    pts = [(w, e) for m, _, w, e in front if m == meth]
    if pts:
        axes[2].loglog(*np.array(pts).T, mk, label=meth)
axes[2].set_xlabel("wall time (s)")
axes[2].set_ylabel("error of $T_1/T_2$")
axes[2].set_title("accuracy-speed front, paper_default")
axes[2].legend(fontsize=8)
fig.tight_layout()
fig.savefig(FIG_DIR / "05_beyond_dsmc.png", dpi=110)

# %% [markdown]
# ## Checks

# %%
for (t, k), cv in tails.items():
    assert int(sols[t].status) == 0, (t, sols[t].attrs.get("message"))
    assert cv["phi"].max() > np.log(1e20), (t, k, cv["phi"].max())     # reaches f/f0 = 1e-20
    far = cv["c"] > 0.6 * cv["c"].max()
    # the large-speed balance describes the far tail (the gain term is neglected in it)
    assert np.max(np.abs(cv["bp"][far][:-2] - cv["bp_wkb"][far][:-2])) < 0.1, (t, k)
    assert np.all((cv["bp"][far][:-2] > 1.4) & (cv["bp"][far][:-2] < 2.05)), (t, k)
light10, light03 = tails[10.0, 0], tails[0.3, 0]
assert light10["c_cross"] > 100                        # paper's bath: crossover far out of reach
far10 = light10["c"] > 0.6 * light10["c"].max()
assert np.all(np.abs(light10["bp"][far10][:-2] - 1.5) < 0.15)   # ... white-noise-like tail
far03 = light03["c"] > 0.6 * light03["c"].max()
assert light03["bp"][far03][:-2].mean() > light10["bp"][far10][:-2].mean() + 0.05  # bends to 2
g_err = [e for m, _, w, e in front if m == "grid"]
d_err = [e for m, _, w, e in front if m == "dsmc"]
g_wall = [w for m, _, w, e in front if m == "grid"]
d_wall = [w for m, _, w, e in front if m == "dsmc"]
assert min(g_err) < 1e-3 and min(g_err) < min(d_err), (g_err, d_err)
print(f"best grid error {min(g_err):.1e} in {g_wall[int(np.argmin(g_err))]:.2f} s; best DSMC "
      f"error {min(d_err):.1e} in {d_wall[int(np.argmin(d_err))]:.2f} s")
se = [(w, e) for m, _, w, e in front if m == "dsmc-stderr"]
if se:   # DSMC standard error falls as wall^(-1/2): time to reach the grid's best error
    w_se, e_se = se[-1]
    t_need = w_se * (e_se / min(g_err)) ** 2
    print(f"DSMC would need about {t_need:.0e} s to reach the grid's best error (1/sqrt(t) law)")
    assert t_need > 100 * g_wall[int(np.argmin(g_err))]
print(f"runtime {time.perf_counter() - t_start:.1f} s")
