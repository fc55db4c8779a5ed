"""The closure as a method: its dataset in the shared schema, and the vectorised T_1/T_2 table
over mass ratios and restitution coefficients (``kinetic closure --mass-ratio ... --alpha ...``)."""
from __future__ import annotations

import time

import numpy as np

from .closure import closure_temperatures, closure_temperatures_batch, scene_arrays
from .physics import bath_coefficients
from .scene import Scene

__all__ = ["closure_dataset", "closure_table"]


def closure_dataset(scene: Scene):
    """Closure result in the shared schema (kinetic.dataset), ``method = "closure"``.

    Temperatures are stored in units of T_b; a2 = a3 = 0 by construction (Maxwellians).
    """
    from . import dataset as D

    t0 = time.perf_counter()
    res = closure_temperatures(scene)
    wall = time.perf_counter() - t0
    Tb = scene.bath_temperature
    ds = D.new_dataset(scene, "closure")
    S = scene.n_species
    D.set_var(ds, "temperature", ("species",), res.temperature / Tb)
    D.set_var(ds, "temperature_ratio", (), res.temperature_ratio)
    D.set_var(ds, "a2", ("species",), np.zeros(S), comment="0 by construction (Maxwellian closure)")
    D.set_var(ds, "a3", ("species",), np.zeros(S), comment="0 by construction (Maxwellian closure)")
    D.set_var(ds, "cooling_rate", ("species",), res.cooling_rate)
    D.set_var(ds, "energy_residual", ("species",), res.residual)
    D.set_var(ds, "iterations", (), res.iterations, long_name="Newton iterations of the closure "
              "(the grid solver's variable of this name counts collision-operator evaluations)")
    D.set_var(ds, "wall_time", (), wall)
    D.set_status(ds, D.STATUS_OK if res.converged else D.STATUS_NOT_CONVERGED, res.message)
    ds.attrs["equation"] = "docs/physics.md#closure (Garzo & Dufty 1999), Maxwellian closure"
    return ds


def closure_table(scene: Scene, mass_ratios, alphas) -> np.ndarray:
    """T_1/T_2 on a grid (len(mass_ratios), len(alphas)): m_2 = m_1 / ratio (m_1 kept), one
    common restitution alpha; everything else from ``scene`` (vectorised)."""
    mr, al = np.meshgrid(np.asarray(mass_ratios, float), np.asarray(alphas, float), indexing="ij")
    mr, al = mr.ravel(), al.ravel()
    args = scene_arrays(scene)
    dim = args.pop("dimension")
    P = mr.size
    m = np.tile(args["masses"], (P, 1))
    m[:, 1] = m[:, 0] / mr
    beta, diff = bath_coefficients(scene.bath.recipe, scene.bath.rate, scene.bath_temperature,
                                   m, scene.bath.noise)
    diff = np.broadcast_to(diff, m.shape).copy()
    res = closure_temperatures_batch(m, args["diameters"], args["densities"], al, beta, diff, dim)
    if not res.converged.all():
        raise RuntimeError("closure did not converge at some table points")
    return res.temperature_ratio.reshape(len(mass_ratios), len(alphas))
