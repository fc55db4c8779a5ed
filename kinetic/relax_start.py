"""Initial states of the relaxation: Maxwellians at given partial temperatures (tails below the
resolved depth raised to it), or the final state of an earlier output file."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import diagnostics as dg
from .grid.radial import RadialGrid

__all__ = ["Start", "maxwell_start", "file_start", "start_state"]


@dataclass
class Start:
    """An isotropic start: ln f_i at physical speeds (callable per species) and T_i."""

    log_f: list
    temperature: np.ndarray
    depth_speed: np.ndarray     # speed where f/f(0) = tail depth, in thermal speeds of T_i
    grids: list | None = None   # the grids of a file start (kept when they fit the preset)
    u: list | None = None


def maxwell_start(scene, temps, depth) -> Start:
    d = scene.dimension
    T = np.asarray(temps, float)
    if T.shape != (scene.n_species,) or not np.all(np.isfinite(T) & (T > 0)):
        raise ValueError(f"initial temperatures = {T.tolist()}: need {scene.n_species} "
                         "positive numbers (one per species)")
    fns = []
    for i in range(scene.n_species):
        m, n, Ti = scene.masses[i], scene.densities[i], T[i]
        fns.append(lambda v, m=m, n=n, Ti=Ti: (np.log(n) + 0.5 * d * np.log(m / (2 * np.pi * Ti))
                                                - m * np.asarray(v) ** 2 / (2 * Ti)))
    return Start(fns, T, np.full(scene.n_species, np.sqrt(-np.log(depth))))


def file_start(scene, ds, depth) -> Start:
    """The final state of an earlier grid output (steady or relaxation): f(species, node) on the
    reduced speeds c(species, node) with the species' temperatures."""
    from .dataset import open_dataset

    if not hasattr(ds, "data_vars"):
        ds = open_dataset(ds)
    if "f" not in ds or "speed" not in ds:
        raise ValueError("initial.from: the file holds no grid distribution f (need the output of "
                         "the grid solver or of a relaxation)")
    if ds["f"].shape[0] != scene.n_species:
        raise ValueError(f"initial.from: the file has {ds['f'].shape[0]} species, the scene "
                         f"{scene.n_species}")
    d = scene.dimension
    fns, T, ds_speed, grids, us = [], [], [], [], []
    for i in range(scene.n_species):
        speeds = np.asarray(ds["speed"].values[i], float)
        Ti = float(ds["temperature"].values[i])
        s = np.sqrt(2 * Ti / scene.masses[i])
        h = float(speeds[1] - speeds[0])
        g = RadialGrid(d, speeds.size, s, speeds.size * h / s)
        u = np.log(np.asarray(ds["f"].values[i], float) * scene.densities[i] / s ** d)
        fns.append(lambda v, g=g, u=u: g.log_f(u, v))
        T.append(Ti)
        ds_speed.append(dg.depth_speed(g, u, scene.masses[i], Ti, depth))
        grids.append(g)
        us.append(u)
    return Start(fns, np.array(T), np.array(ds_speed), grids, us)


def start_state(scene, initial, depth) -> Start:
    if initial is None:
        initial = scene.initial
    if initial is None:
        return maxwell_start(scene, np.full(scene.n_species, scene.bath_temperature), depth)
    if hasattr(initial, "anisotropic"):             # a kinetic.scene.Initial
        if initial.anisotropic:
            raise ValueError("initial.axis_temperatures / initial.drift: the radial grids hold "
                             "isotropic states only (zero drift, equal axis temperatures)")
        if initial.source is not None:
            return file_start(scene, initial.source, depth)
        if initial.axis_temperatures is not None:
            return maxwell_start(scene, [row[0] for row in initial.axis_temperatures], depth)
        if initial.temperatures is None:
            return maxwell_start(scene, np.full(scene.n_species, scene.bath_temperature), depth)
        return maxwell_start(scene, initial.temperatures, depth)
    if isinstance(initial, str) or hasattr(initial, "data_vars") or hasattr(initial, "__fspath__"):
        return file_start(scene, initial, depth)
    return maxwell_start(scene, initial, depth)


# ------------------------------------------------------------------ grids and records
