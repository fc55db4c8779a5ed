"""DSMC relaxation: temperature time series from a given start, averaged over independent seeds.

    relax_dsmc(scene, t_end, sample_interval, seeds=8, particles=4000, initial=None)
        -> xarray.Dataset (method "dsmc", attribute mode "relax")

Every seed runs :func:`dsmc_check.homogeneous.simulate` on the system of the scene
(:func:`dsmc_check.homogeneous.system_from_scene`) from Maxwellians at the initial temperatures
(``initial``, else the scene's ``[initial] temperatures``, else T_b) and records
T_i(t_k) = m_i <|v|^2>_i / d at t_k = k * sample_interval (k >= 1). The seeds are independent
(SeedSequence children of ``base_seed``), so the mean over seeds has the standard error
std / sqrt(seeds) at every time: the same T_i(t) as the grid relaxation
(kinetic.relaxation.relax), with errors, for one plot. The finite-N (Kac) bias is O(1/N).
"""
from __future__ import annotations

import time

import numpy as np

from .sampling import simulate
from .system import system_from_scene

__all__ = ["relax_dsmc"]


def _initial_temperatures(scene, initial):
    if initial is None and scene.initial is not None:
        if scene.initial.source is not None or scene.initial.anisotropic:
            raise ValueError("relax_dsmc: starts from isotropic Maxwellians (initial.temperatures)")
        initial = scene.initial.temperatures
    if initial is None:
        return np.full(scene.n_species, scene.bath_temperature)
    T = np.asarray(initial, float)
    if T.shape != (scene.n_species,) or not np.all(np.isfinite(T) & (T > 0)):
        raise ValueError(f"initial = {T.tolist()}: need {scene.n_species} positive temperatures")
    return T


def relax_dsmc(scene, t_end, sample_interval, seeds=8, particles=4000, initial=None,
               base_seed=2024):
    """Mean and standard error over ``seeds`` runs of T_i(t); see the module docstring."""
    from kinetic import dataset as kd

    if not (np.isfinite(t_end) and t_end > 0 and sample_interval > 0):
        raise ValueError(f"t_end = {t_end!r}, sample_interval = {sample_interval!r}: need "
                         "positive times")
    if int(seeds) < 2:
        raise ValueError(f"seeds = {seeds!r}: need at least 2 for an error")
    T0 = _initial_temperatures(scene, initial)
    system = system_from_scene(scene, int(particles))
    d = scene.dimension
    children = np.random.SeedSequence(base_seed).spawn(int(seeds))
    wall = time.perf_counter()
    series, interrupted = [], False
    for child in children:
        seed = int(child.generate_state(1)[0])
        rec = simulate(system, float(t_end), float(sample_interval), seed, T0)
        if rec["interrupted"]:
            interrupted = True
            break
        series.append(system.masses[None, :] * rec["moments"][:, :, 0] / d)
    if len(series) < 2:
        raise KeyboardInterrupt if interrupted else RuntimeError("no complete DSMC run")
    n = min(s.shape[0] for s in series)
    arr = np.array([s[:n] for s in series])                     # (seeds, t, species)
    t = (np.arange(n) + 1) * float(sample_interval)
    ds = kd.new_dataset(scene, "dsmc")
    ds.coords["t"] = ("t", t)
    ds["t"].attrs = dict(kd.VARIABLES["t"])
    kd.set_var(ds, "temperature_t", ("t", "species"), arr.mean(0))
    kd.set_var(ds, "temperature_t_stderr", ("t", "species"),
               arr.std(0, ddof=1) / np.sqrt(arr.shape[0]))
    if scene.n_species >= 2:
        ratio = arr[:, :, 0] / arr[:, :, 1]
        kd.set_var(ds, "temperature_ratio_t", ("t",), ratio.mean(0),
                   long_name="temperature ratio T_1/T_2 (t)")
        kd.set_var(ds, "temperature_ratio_t_stderr", ("t",),
                   ratio.std(0, ddof=1) / np.sqrt(arr.shape[0]),
                   long_name="standard error of T_1/T_2 (t)")
    kd.set_var(ds, "initial_temperature", ("species",), T0, long_name="initial temperature T_i(0)")
    kd.set_var(ds, "wall_time", (), time.perf_counter() - wall)
    kd.set_status(ds, kd.STATUS_NOT_CONVERGED if interrupted else kd.STATUS_OK,
                  f"{len(series)} seeds x {system.n_total} particles" +
                  ("; interrupted" if interrupted else ""))
    ds.attrs.update({"mode": "relax", "seeds": len(series), "particles": int(system.n_total)})
    return ds
