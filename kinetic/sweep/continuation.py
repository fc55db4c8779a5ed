"""Continuation between sweep points: a point starts from its neighbour's converged solution.

A finished point of a method that accepts a ``start`` option (the grid solver) leaves a small
*state*: its finest grid's distribution as ln f at the reduced speeds c = |v| / sqrt(2 T_i / m_i)
(dataset variables ``f`` and ``c``), its temperatures T_i, the Maxwellian closure's T_i^cl, and
the grid solver's cold-start model at the same c and T_i (``model``: Maxwellian bulk with the
large-speed balance tail, :func:`kinetic.methods.grid_pipeline.initial_guess`).  A neighbouring
point (other masses, restitution, bath ...) starts from it rescaled:

    T_i^start = T_i^cl(new) * T_i / T_i^cl                  (the closure predicts the change),
    ln f_i^start(c) = ln f_i(c) - model_i(c) + model_i^new(c)   (one neighbour: its departure
                                                            from the model, on the new model),
    ln f_i^start(c) = (1 + t) ln f_i^(1)(c) - t ln f_i^(2)(c)   (two neighbours k-1, k-2 on one
                                                            axis line: secant predictor,
                                                            t = (x - x_1) / (x_1 - x_2)),

normalised to the new densities, on a radial grid with the neighbour's points and reduced end
speed scaled to T_i^start (:class:`kinetic.grid.radial.RadialGrid`).  The grid solver takes it
in place of its sizing pass (``kinetic.methods.grid_pipeline.Pipeline.from_start``): the start's
temperatures become the scale temperatures, its tail sizes the grids, then the preset's final
solves and error budget run as for a cold start.  The result differs from a cold start only
through the scale temperatures and grid ends, by much less than the reported ``*_error``
(tests/test_sweep.py).  Measured on paper_fig2_sweep (standard): 8-11 operator evaluations per
point against 12-13 (up to 103 near alpha = 0.95) from cold starts.  E. L. Allgower and K. Georg,
*Introduction to Numerical Continuation Methods* (SIAM 2003), ch. 2 (predictor-corrector).
"""
from __future__ import annotations

import json

import numpy as np

__all__ = ["state_of", "start_from", "accepts_start"]


def accepts_start(method: str) -> bool:
    """Whether ``method`` takes a ``start`` option (continuation applies to it)."""
    from ..methods import METHODS
    m = METHODS.get(method)
    return m is not None and "start" in m.options


def state_of(ds, scene=None) -> dict | None:
    """The continuation state of a finished point's dataset (None: nothing to continue from).

    Keys: ``c`` and ``log_f`` (species x node lists), ``temperature`` and
    ``closure_temperature`` (per species), ``dimension``."""
    try:
        if int(ds["status"].values) == 2 or "f" not in ds or "c" not in ds:
            return None
        f = np.asarray(ds["f"].values, float)
        c = np.asarray(ds["c"].values, float)
        T = np.asarray(ds["temperature"].values, float)
        Tc = np.asarray(json.loads(ds.attrs["closure_temperature"]), float)
    except (KeyError, ValueError, TypeError):
        return None
    with np.errstate(divide="ignore"):
        lf = np.log(f)
    if not (np.all(np.isfinite(lf)) and np.all(np.isfinite(c)) and np.all(T > 0)
            and np.all(Tc > 0)):
        return None
    model = None if scene is None else _model(scene, c, T).tolist()
    return {"c": c.tolist(), "log_f": lf.tolist(), "temperature": T.tolist(),
            "closure_temperature": Tc.tolist(), "dimension": int(ds.attrs.get("dimension", 0)),
            "model": model}


def _model(scene, c, T):
    """ln f of the grid solver's cold start (Maxwellian bulk, large-speed balance tail;
    :func:`kinetic.methods.grid_pipeline.initial_guess`) at reduced speeds ``c`` (species x
    node) and temperatures ``T``, in the units of the stored ``f`` (n = 1, speed unit
    sqrt(2 T_i / m_i))."""
    from ..grid.radial import RadialGrid
    from ..methods.grid_pipeline import initial_guess
    N = c.shape[1]
    grids = [RadialGrid(scene.dimension, N, float(np.sqrt(2.0 * T[i] / scene.masses[i])),
                        float(N * (c[i, 1] - c[i, 0]))) for i in range(scene.n_species)]
    u = initial_guess(scene, grids, T)
    out = []
    for i, (g, ui) in enumerate(zip(grids, u)):
        s = g.thermal_speed
        out.append(ui + scene.dimension * np.log(s) - np.log(scene.densities[i]))
    return np.array(out)


def _combine(states, weights):
    """Linear combination of states on the same reduced nodes (secant predictor); None if the
    node sets differ."""
    c0 = np.asarray(states[0]["c"])
    if any(np.asarray(s["c"]).shape != c0.shape for s in states):
        return None
    # same number of nodes: interpolate the others onto the first one's reduced speeds
    from ..grid.radial import RadialGrid
    lf, lr = 0.0, 0.0
    for s, w in zip(states, weights):
        c, l = np.asarray(s["c"]), np.asarray(s["log_f"])
        on = []
        for i in range(c.shape[0]):
            g = RadialGrid(int(s["dimension"]), c.shape[1], 1.0, float(c.shape[1] * (c[i, 1] - c[i, 0])))
            on.append(g.log_f(l[i], c0[i]))
        lf = lf + w * np.array(on)
        lr = lr + w * np.log(np.asarray(s["temperature"]) / np.asarray(s["closure_temperature"]))
    return {"c": c0, "log_f": lf, "ratio": np.exp(lr)}


def start_from(scene, states: list, step: float | None = None):
    """``(grids, u)`` for ``scene`` from one state (nearest neighbour) or two states on a line
    (``[k-1, k-2]``, extrapolated by ``step`` = (x - x_1) / (x_1 - x_2) in the axis value x);
    None when the states do not fit the scene (other dimension or species count) or the
    closure has no steady state."""
    from ..closure import closure_temperatures
    from ..grid.radial import RadialGrid

    states = [s for s in states if s is not None]
    if not states:
        return None
    S, d = scene.n_species, scene.dimension
    if any(np.asarray(s["c"]).shape[0] != S or int(s["dimension"]) != d for s in states):
        return None
    comb = None
    if len(states) >= 2 and step is not None and np.isfinite(step):
        comb = _combine(states[:2], (1.0 + step, -step))
    relative = comb is None and states[0].get("model") is not None
    if comb is None:
        s = states[0]
        comb = {"c": np.asarray(s["c"]), "log_f": np.asarray(s["log_f"]),
                "ratio": np.asarray(s["temperature"]) / np.asarray(s["closure_temperature"])}
    cl = closure_temperatures(scene)
    if not cl.converged or not np.all(np.isfinite(cl.temperature)):
        return None
    T = np.asarray(cl.temperature, float) * comb["ratio"]
    c, lf = comb["c"], comb["log_f"]
    if relative:   # the neighbour's departure from the cold-start model, on this scene's model
        lf = lf - np.asarray(states[0]["model"]) + _model(scene, c, T)
    N = c.shape[1]
    grids = [RadialGrid(d, N, float(np.sqrt(2.0 * T[i] / scene.masses[i])),
                        float(N * (c[i, 1] - c[i, 0]))) for i in range(S)]
    return grids, [np.ascontiguousarray(lf[i], float) for i in range(S)]
