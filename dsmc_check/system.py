"""The finite particle system of the homogeneous DSMC: counts, volume, pair types, bath arrays.

Model (docs/physics.md#model and docs/physics.md#heat-bath and docs/physics.md#anisotropy): ``N_i = round(x_i N)`` particles of species i (at least 2, else
refused), volume ``V = N / n``; pair type p = (i, j) with ``P_p`` pairs and rate constant
``K_p = sigma_ij^(d-1) B_1 / V`` per unit relative speed.  Bath: friction ``beta_i``,
diffusion ``D_i``, stationary variance ``T_b / m_i``; optionally per-axis bath temperatures
``T_k`` and constant forces ``F_i`` (friction baths only), held as ``sqrt(T_k / m_i)`` and the
drift ``F_i / (m_i beta_i)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["System", "build_system", "system_from_scene", "particle_counts", "scene_forces"]


def _angular_b1(d: int) -> float:
    """``B_1 = pi^((d-1)/2) / Gamma((d+1)/2)`` (2 in 2-D, pi in 3-D), docs/physics.md#collision-integral."""
    return math.pi ** ((d - 1) / 2) / math.gamma((d + 1) / 2)


@dataclass
class System:
    """Arrays describing the finite particle system (all float64/int64 numpy arrays)."""

    dimension: int
    counts: np.ndarray        # (S,) N_i
    offsets: np.ndarray       # (S+1,)
    masses: np.ndarray        # (S,)
    beta: np.ndarray          # (S,) friction beta_i, 1/time
    var: np.ndarray           # (S,) stationary variance per component D_i/beta_i = T_b/m_i
    diff: np.ndarray          # (S,) D_i, velocity^2/time
    volume: float             # V = N / n
    pair_i: np.ndarray        # (P,) species of the first member of pair type p
    pair_j: np.ndarray        # (P,)
    npairs: np.ndarray        # (P,) number of pairs of type p
    kpair: np.ndarray         # (P,) sigma_ij^(d-1) B_1 / V
    alpha_p: np.ndarray       # (P,) restitution of type p
    sqvar: np.ndarray | None = None   # (S, d) sqrt(T_k / m_i): per-axis bath (general bath)
    drift: np.ndarray | None = None   # (S, d) F_ik / (m_i beta_i): force drift (general bath)
    axis_temperatures: np.ndarray | None = None  # (d,) T_k
    forces: np.ndarray | None = None  # (S, d) F_ik
    notes: tuple = ()         # remarks for the output message (e.g. represented fractions)

    @property
    def n_total(self) -> int:
        return int(self.offsets[-1])

    @property
    def general(self) -> bool:
        """Per-axis bath temperatures or forces: the general bath update and peculiar moments."""
        return self.sqvar is not None

    @property
    def white_noise(self) -> bool:
        """White noise (no friction, some diffusion): nothing holds the centre of mass."""
        return bool(np.all(self.beta <= 0) and np.any(self.diff > 0))

    @property
    def no_bath(self) -> bool:
        return bool(np.all(self.beta <= 0) and np.all(self.diff <= 0))


def particle_counts(densities, particles: int, names=None) -> tuple[np.ndarray, tuple]:
    """``N_i = round(x_i N)``; refuses a species with fewer than 2 particles.

    A trace species (``x_i N < 1.5``) is not raised silently: :class:`ValueError` says how many
    particles it would need.  Where rounding moves a species' fraction by more than 1 % of
    ``x_i`` the returned notes give the represented fraction.
    """
    n = np.asarray(densities, dtype=np.float64)
    x = n / n.sum()
    counts = np.rint(x * particles).astype(np.int64)
    names = list(names) if names is not None else [f"species[{i}]" for i in range(x.size)]
    for i, c in enumerate(counts):
        if c < 2:
            need = int(math.ceil(1.5 / x[i])) if x[i] > 0 else 0
            raise ValueError(
                f"{names[i]}: concentration {x[i]:.3g} gives {x[i] * particles:.3g} particles "
                f"of {particles}; the DSMC needs at least 2 per species: use particles >= "
                f"{need} or leave the species out")
    if counts.max() >= 2 ** 32:
        raise ValueError(f"particles = {particles}: at most 2^32 - 1 per species")
    notes = []
    frac = counts / counts.sum()
    for i in range(x.size):
        if abs(frac[i] - x[i]) > 0.01 * x[i]:
            notes.append(f"{names[i]}: represented concentration {frac[i]:.4g} "
                         f"({counts[i]} particles) for {x[i]:.4g}")
    return counts, tuple(notes)


def _general_bath(d, m, beta, diff, axis_temperatures, forces):
    """``(sqvar, drift, T_k, F)`` of the general bath update, or four Nones (isotropic, no
    force).  Needs friction (recipe 1 or 2) for every species."""
    ns = m.size
    tk = None if axis_temperatures is None else np.asarray(axis_temperatures, dtype=np.float64)
    f = None if forces is None else np.asarray(forces, dtype=np.float64)
    if f is not None and not np.any(f != 0.0):
        f = None
    if tk is None and f is None:
        return None, None, None, None
    if np.any(beta <= 0):
        raise ValueError("per-axis bath temperatures and forces need a bath with friction "
                         "(recipe 1 or 2): without friction the force accelerates for ever")
    if tk is not None and (tk.shape != (d,) or np.any(~(tk > 0)) or np.any(~np.isfinite(tk))):
        raise ValueError(f"axis_temperatures = {tk.tolist()}: need {d} positive finite values")
    if f is not None and (f.shape != (ns, d) or np.any(~np.isfinite(f))):
        raise ValueError(f"forces: need a finite ({ns}, {d}) array, got shape {f.shape}")
    if tk is None:  # isotropic bath temperature T_b = D_i m_i / beta_i
        tk = np.full(d, float(diff[0] * m[0] / beta[0]))
    fz = np.zeros((ns, d)) if f is None else f
    sqvar = np.sqrt(tk[None, :] / m[:, None])
    drift = fz / (m[:, None] * beta[:, None])
    return sqvar, drift, tk, fz


def build_system(dimension, masses, diameters, densities, restitution, friction, diffusion,
                 particles: int, axis_temperatures=None, forces=None, names=None) -> System:
    """Particle system for plain arrays (scene-independent helper).

    ``friction`` = beta_i, ``diffusion`` = D_i (docs/physics.md#heat-bath).  ``N_i = round(x_i N)``, at
    least 2 per species (else ValueError, :func:`particle_counts`); ``V = N_total / sum n_i``.
    Optional (docs/physics.md#anisotropy, friction baths only): ``axis_temperatures`` (d,) bath temperature
    per axis ``T_k`` (stationary variance ``T_k / m_i`` per component), ``forces`` (S, d)
    constant force ``F_i`` (drift ``F_i / (m_i beta_i)``).
    """
    d = int(dimension)
    m = np.asarray(masses, dtype=np.float64)
    s = np.asarray(diameters, dtype=np.float64)
    n = np.asarray(densities, dtype=np.float64)
    a = np.asarray(restitution, dtype=np.float64)
    beta = np.asarray(friction, dtype=np.float64)
    diff = np.asarray(diffusion, dtype=np.float64)
    ns = m.size
    counts, notes = particle_counts(n, particles, names)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    volume = float(counts.sum() / n.sum())
    var = np.where(beta > 0, diff / np.where(beta > 0, beta, 1.0), 0.0)
    sqvar, drift, tk, fz = _general_bath(d, m, beta, diff, axis_temperatures, forces)
    b1 = _angular_b1(d)
    pi_, pj_, npairs, kp, al = [], [], [], [], []
    for i in range(ns):
        for j in range(i, ns):
            sig = 0.5 * (s[i] + s[j])
            pi_.append(i)
            pj_.append(j)
            npairs.append(counts[i] * (counts[i] - 1) / 2.0 if i == j
                          else float(counts[i] * counts[j]))
            kp.append(sig ** (d - 1) * b1 / volume)
            al.append(a[i, j])
    return System(d, counts, offsets, m, beta, var, diff, volume,
                  np.array(pi_, dtype=np.int64), np.array(pj_, dtype=np.int64),
                  np.array(npairs), np.array(kp), np.array(al), sqvar, drift, tk, fz, notes)


def scene_forces(scene):
    """(S, d) constant forces of a scene's species (``Species.force``), or None if none has one."""
    fs = [getattr(sp, "force", None) for sp in scene.species]
    if all(f is None for f in fs):
        return None
    d = scene.dimension
    return np.array([[0.0] * d if f is None else list(f) for f in fs], dtype=np.float64)


def system_from_scene(scene, particles: int) -> System:
    """:func:`build_system` for a :class:`kinetic.scene.Scene` (per-axis bath temperatures
    ``scene.bath.axis_temperatures`` and forces ``Species.force`` where the scene has them)."""
    return build_system(scene.dimension, scene.masses, scene.diameters, scene.densities,
                        scene.restitution, scene.friction, scene.diffusion, particles,
                        axis_temperatures=getattr(scene.bath, "axis_temperatures", None),
                        forces=scene_forces(scene), names=scene.names)
