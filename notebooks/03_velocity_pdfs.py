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
# # 03 - Rescaled velocity pdfs and their tails (paper Figs. 5 and 6)
#
# Paper DSMC parameters (recipe 2, $\tau_b = 10$, $\tau_c = 0.16$, $T_b = 1$, equal
# concentrations), $m_1 = 0.5$ and $m_2 = 1$ (Fig. 5) or $m_2 = 5$ (Fig. 6), several $\alpha$.
# Top: the pdf of one Cartesian velocity component of each species, scaled to unit variance
# ($w = v_x/\sqrt{T_i/m_i}$), on a log axis against the unit Gaussian; lines = grid solver,
# markers = our DSMC (same bins). Bottom: the grid solver's tails: overpopulation
# $R(c) = f(c)/f_M(c)$ against the Maxwellian at the species' own $T_i$, and the local exponent
# $b(c) = d\ln\phi/d\ln c$, $\phi = -\ln(f(c)/f(0))$, $c = |v|/\sqrt{2T_i/m_i}$.
#
# **Paper vs us.** The paper saw the departure from the Gaussian grow with inelasticity and with
# the mass asymmetry, the two species' rescaled pdfs differ in the tails, and "the rescaled pdf of
# the lighter species has slightly broader tails". We find all three: at $\alpha = 0.2$ and
# $m_2/m_1 = 10$ the light species' $R(3)$ is about 3.1 against 2.1 for the heavy one, and its
# local exponent is lower ($b(4) \approx 1.6$ against 1.74), while at $m_2 = 1$ the two species
# are closer ($R(3)$ = 2.8 and 2.5). Mass asymmetry raises the light species' overpopulation
# (2.8 at $m_2 = 1$, 3.1 at $m_2 = 5$). The paper's statement is true only at strong
# inelasticity: at $\alpha = 0.8$ the light species is *under*populated at $c = 3$ ($R = 0.69$,
# $a_2 < 0$) while the heavy one is slightly overpopulated ($R = 1.07$). Caveat: in the *bulk* (fourth moment) the order can differ ($a_2$ of the two
# species is close and the heavy one's is larger at $\alpha = 0.5$), so "broader tails" is a
# statement about $c \gtrsim 2.5$. Grid and DSMC agree bin by bin within twice the Poisson errors (the snapshots are
# correlated) down to
# pdf $\sim 10^{-4}$ (below that DSMC has no counts in small mode); that is the expected outcome,
# both solve the same Boltzmann equation. The paper's DSMC picked collision partners in its own
# way (within a radius $r_B$, a fixed collision probability per particle), so its pdfs need not
# coincide with ours quantitatively; with 1000 particles it reached pdf $\sim 10^{-4}$ at best
# and could not measure $b(c)$.

# %% tags=["parameters"]
import os

SIZE = os.environ.get("KINETIC_NOTEBOOK_SIZE", "small")   # "small" (CI, ~25 s) or "full"
FULL = SIZE == "full"
PRESET = "standard" if FULL else "draft"
PARTICLES = 100_000 if FULL else 10_000
DSMC_TIME_MFT = 2000 if FULL else 300
ALPHAS = [0.2, 0.5, 0.8] if FULL else [0.2, 0.8]
M2 = [1.0, 5.0]
INFLATE = 2.0        # DSMC histogram error = INFLATE x Poisson (correlated snapshots)

# %%
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from kinetic.compare import compare
from kinetic.scene import load_scene

HERE = Path.cwd() if Path.cwd().name == "notebooks" else Path.cwd() / "notebooks"
FIG_DIR = Path(os.environ.get("KINETIC_FIGURE_DIR", HERE / "figures"))  # tests redirect it
FIG_DIR.mkdir(parents=True, exist_ok=True)
t_start = time.perf_counter()
base = load_scene("paper_default")
TAU_C = base.mean_free_time()


def by(ds, m):
    return ds.sel({"method": m})


res = {}
seed = 300
for m2 in M2:
    for a in ALPHAS:
        seed += 1
        sc = base.with_fields({"species[1].mass": m2, "collisions.restitution": a})
        res[m2, a] = compare(sc, methods=("grid", "dsmc"), preset=PRESET, particles=PARTICLES,
                             time=DSMC_TIME_MFT * TAU_C, seed=seed)
        ds = res[m2, a]
        print(f"m2 = {m2:g}, alpha = {a:g}: T1/T2 grid {float(by(ds, 'grid').temperature_ratio):.4f}"
              f" dsmc {float(by(ds, 'dsmc').temperature_ratio):.4f}; a2 grid "
              f"{by(ds, 'grid').a2.values.round(4)} dsmc {by(ds, 'dsmc').a2.values.round(4)}")


# %%
def tail_curves(g):
    """R(c) and b(c) of the grid solution on its nodes (reduced f, ∫ f d^2c = 1)."""
    out = []
    for k in range(g.sizes["species"]):
        c = g.c.values[k]
        lf = np.log(g.f.values[k])
        # ln f(0) from a fit ln f = A + B c^2 through the first nodes
        lf0 = np.polyval(np.polyfit(c[:3] ** 2, lf[:3], 1), 0.0)
        phi = lf0 - lf
        R = np.exp(lf + c ** 2) * np.pi              # f / f_M, f_M = exp(-c^2) / pi in 2-D
        b = np.gradient(np.log(phi), np.log(c))
        out.append((c, R, b))
    return out


w = res[M2[0], ALPHAS[0]].w_bin.values
gauss = np.exp(-w ** 2 / 2) / np.sqrt(2 * np.pi)
fig, axes = plt.subplots(2, 2, figsize=(11, 8))
colors = plt.cm.coolwarm(np.linspace(0, 1, len(ALPHAS)))
for ax, m2 in zip(axes[0], M2):
    ax.semilogy(w, gauss, "k--", lw=1, label="Gaussian")
    for c, a in zip(colors, ALPHAS):
        ds = res[m2, a]
        for k, (ls, mk) in enumerate((("-", "o"), (":", "^"))):
            gp = by(ds, "grid").component_pdf.values[k]
            dp = by(ds, "dsmc").component_pdf.values[k]
            ax.semilogy(w, gp, ls, color=c, label=f"grid {ds.species.values[k]}, $\\alpha$={a:g}")
            sel = (w > 0) & (dp > 0)
            ax.semilogy(w[sel][::3], dp[sel][::3], mk, ms=3, color=c, mfc="none")
    ax.set_ylim(1e-8, 1)
    ax.set_xlim(-6, 6)
    ax.set_xlabel(r"$w = v_x / \sqrt{T_i/m_i}$")
    ax.set_ylabel("pdf (unit variance)")
    ax.set_title(f"$m_1 = 0.5$, $m_2 = {m2:g}$ (paper Fig. {5 if m2 == 1 else 6}); "
                 "markers: DSMC ($w > 0$)")
axes[0][0].legend(fontsize=6, ncol=2)
a_min = min(ALPHAS)
for m2, ls in zip(M2, ("--", "-")):
    for k, (col, (c, R, b)) in enumerate(zip(("C0", "C3"), tail_curves(by(res[m2, a_min], "grid")))):
        lab = f"{res[m2, a_min].species.values[k]}, $m_2$ = {m2:g}"
        axes[1][0].semilogy(c, R, ls, color=col, label=lab)
        axes[1][1].plot(c, b, ls, color=col, label=lab)
axes[1][0].set_xlabel("$c$")
axes[1][0].set_ylabel("overpopulation $R(c) = f/f_M$")
axes[1][0].set_title(f"grid, $\\alpha = {a_min:g}$")
axes[1][0].set_xlim(0, 8)
axes[1][0].set_ylim(0.5, 1e12)
axes[1][0].legend(fontsize=8)
axes[1][1].axhline(2, color="0.5", lw=0.8)
axes[1][1].axhline(1.5, color="0.5", lw=0.8, ls=":")
axes[1][1].set_xlim(0.3, 10)
axes[1][1].set_ylim(1.3, 2.05)
axes[1][1].set_xlabel("$c$")
axes[1][1].set_ylabel(r"local exponent $b(c)$")
axes[1][1].set_title("2 = Gaussian, 3/2 = white-noise tail")
fig.tight_layout()
fig.savefig(FIG_DIR / "03_velocity_pdfs.png", dpi=110)

# %% [markdown]
# ## Checks
# Grid and DSMC pdfs bin by bin (Poisson errors of the DSMC counts; bins with at least 50
# counts); departure from the Gaussian grows with inelasticity and mass asymmetry; the light
# species has the broader tail.

# %%
summary = {}
for (m2, a), ds in res.items():
    g, d = by(ds, "grid"), by(ds, "dsmc")
    assert int(g.status) == 0, (m2, a, g.attrs.get("message"))
    n = d.component_counts.values
    gp, dp = g.component_pdf.values, d.component_pdf.values
    ok = n >= 50
    # Poisson errors inflated by INFLATE: the snapshots (every 2 tau_c) are not independent,
    # the heavy species' velocity decorrelates only over several collision times (measured:
    # neighbouring bins deviate together, with a sign that changes with the seed)
    z = (dp[ok] - gp[ok]) / (INFLATE * dp[ok] / np.sqrt(n[ok]))
    summary[m2, a] = (np.abs(z).max(), np.mean(z ** 2))
    assert np.abs(z).max() < 4 and np.mean(z ** 2) < 2.0, (m2, a, np.abs(z).max(), np.mean(z ** 2))
    lowest = dp[ok].min()
    assert lowest < 1e-3, lowest                      # the comparison reaches into the tail
print({k: tuple(np.round(v, 2)) for k, v in summary.items()})

gA = {key: by(ds, "grid") for key, ds in res.items()}
ic3 = int(np.argmin(abs(gA[M2[0], a_min].c_tail.values - 3)))
ic4 = int(np.argmin(abs(gA[M2[0], a_min].c_tail.values - 4)))
R3 = {key: g.overpopulation.values[:, ic3] for key, g in gA.items()}
b4 = {key: g.tail_exponent.values[:, ic4] for key, g in gA.items()}
for key in res:
    print(f"m2 = {key[0]:g}, alpha = {key[1]:g}: R(3) = {R3[key].round(3)}, b(4) = {b4[key].round(3)}")
a_max = max(ALPHAS)
# inelasticity increases the overpopulation, for both species and both mass ratios
assert all(np.all(R3[m2, a_min] > R3[m2, a_max]) for m2 in M2)
# mass asymmetry increases it for the light species (Fig. 6 vs Fig. 5)
assert R3[5.0, a_min][0] > 1.05 * R3[1.0, a_min][0], (R3[5.0, a_min], R3[1.0, a_min])
# the lighter species has the broader tail (paper: "slightly broader tails"), clearly at m2/m1 = 10
assert R3[5.0, a_min][0] > 1.3 * R3[5.0, a_min][1], R3[5.0, a_min]
assert b4[5.0, a_min][0] < b4[5.0, a_min][1] - 0.05, b4[5.0, a_min]
# ... but not at weak inelasticity: at alpha = 0.8 the light species is underpopulated at c = 3
assert R3[5.0, a_max][0] < 1 < R3[5.0, a_max][1], R3[5.0, a_max]
# local exponent between the white-noise 3/2 and the Gaussian 2 at c = 4
assert all(np.all((b > 1.45) & (b < 2.0)) for b in b4.values()), b4
print(f"runtime {time.perf_counter() - t_start:.1f} s")
