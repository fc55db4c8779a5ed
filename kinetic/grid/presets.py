"""Accuracy presets of the grid solver and the one place where its options are resolved.

A preset fixes the two final grid sizes, the quadrature sizes, the tolerance, the sizing pass,
the error checks and the factors of the error model.  The discretisation error is fourth order
in the grid step (log-f interpolation, fourth-order differences and weights; docs/numerics.md),
so the two grids of a preset give a Richardson extrapolation X2 + (X2 - X1) / ((N2/N1)^4 - 1);
|X2 - X1| is the grid part of the error.  The quadrature part is |X(res+) - X(res)| on the
coarser grid with every quadrature size increased (:func:`refined`).  How the parts and the
identity residuals make the error bar: :func:`kinetic.methods.grid_budget.combine`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import SolverError
from ..operators.resolution import Resolution

__all__ = ["Preset", "PRESETS", "refined", "resolve_preset", "scene_options", "MIN_POINTS",
           "DEFAULT_LATTICE_SEED"]

#: fewest points per grid the fourth-order stencils allow
MIN_POINTS = 12
#: seed of the random shifts of the angular lattice (``randomisations``; ``[grid] seed``)
DEFAULT_LATTICE_SEED = 12345


@dataclass(frozen=True)
class Preset:
    """Accuracy preset: grid sizes of the final solves, quadrature sizes, tolerance."""

    points: tuple = (48, 96)
    resolution: Resolution = Resolution()
    #: quadrature of 3-D scenes where it differs from ``resolution`` (None: the same rule)
    resolution_3d: Resolution | None = None
    tol: float = 1e-10
    sizing_points: int = 32       # 0: no sizing pass (grids sized from the start's tail)
    randomisations: int = 0
    tail_depth: float = 1e-22
    quadrature_check: bool = True  # estimate the quadrature error with a refined rule
    residual_limit: float = 1e-2   # largest accepted |residual| of the exact moment identities
    # error model (kinetic.methods.grid_budget.combine; calibrated, docs/numerics.md "error model")
    grid_safety: float = 3.0           # F_g of the grid convergence index F_g grid/(r^4 - 1)
    quadrature_safety: float = 2.0     # F_q: bar >= F_q * quadrature part
    residual_weight: float = 1.0       # w: bar >= w * identity residual (in the quantity)
    unchecked_quadrature: float = 0.0  # no quadrature check: quadrature part = this * grid part
    max_iterations: int = 80       # Newton steps of the pseudo-transient fallback
    lattice_seed: int = DEFAULT_LATTICE_SEED

    def for_dimension(self, dimension: int) -> "Preset":
        """The preset as solved in ``dimension``: in 3-D its ``resolution_3d`` (if any) in
        place of ``resolution``."""
        if int(dimension) == 3 and self.resolution_3d is not None:
            return replace(self, resolution=self.resolution_3d, resolution_3d=None)
        return self


#: Error-model factors (kinetic.methods.grid_budget.combine) and residual limits per preset,
#: calibrated by tests/benchmarks/error_calibration.py (coverage >= 95 % against a refined
#: reference on a suite of scenes; docs/numerics.md#error-model): grid_safety 3 is Roache's
#: two-grid factor, except quick and draft, whose grid pairs (12, 16) and (16, 24) are too coarse
#: and too close for the asymptotic range (draft: one scene's error 1.3x the grid change; quick:
#: 92 % held-out coverage with 3, 97.8 % on a fresh held-out design with 6): 6; quadrature_safety 2 holds when refining at least
#: halves the quadrature error; the identity residual enters at face value (weight 1); quick's
#: quadrature part, not measured, is taken as half its grid part.  The residual limit is the
#: identity residual the preset's accuracy allows (the residuals run ~3-10x the values' errors).
#: ``resolution_3d``: fine's own 3-D rule (tests/benchmarks/fine_cost_3d.py).  On one fixed grid
#: of ``spheres_3d`` against partner 12, angles 32, impact 16, azimuths 20 the errors of one size
#: lowered at a time are partner 6 4e-7, azimuths 10 4e-7 and 12 7e-8, angles 16 2e-8, impact 6
#: 3e-8, and (6, 16, 6, 12) cuts fine/standard from 10.9x to 4.8x (``spheres_3d``) and 12.6x to
#: 5.4x (3-D mixture) with the error of the 2-D rule there; but on a held-out strongly inelastic
#: 3-D scene (alpha 0.1, white noise, weak bath) its errors (5e-6 to 8e-5) were those of standard,
#: 100x those of (6, 24, 10, 12).  So the cheaper rule holds only for pairs with kick factor
#: (1 + 1/alpha) max(mu) <= 3, where no extra points are added (operators.collision.
#: pair_extra_points; measured accurate above: ``spheres_3d`` 1.5 and 2.73, the 3-D mixture
#: up to 1.94, the held-out alpha = 0.9 scene 1.92); stronger pairs (the held-out alpha = 0.1
#: scene: up to 10) keep (6, 24, 10, 12) (``Resolution.strong``).
PRESETS = {
    "quick": Preset(points=(12, 16), resolution=Resolution(4, 7.0, 8, 4, 6), tol=1e-8,
                    sizing_points=0, quadrature_check=False, residual_limit=1e-2,
                    grid_safety=6.0, quadrature_safety=2.0, residual_weight=1.0,
                    unchecked_quadrature=0.5),
    "draft": Preset(points=(16, 24), resolution=Resolution(4, 7.0, 12, 4, 6), tol=1e-9,
                    sizing_points=16, residual_limit=1e-2,
                    grid_safety=6.0, quadrature_safety=2.0, residual_weight=1.0),
    "standard": Preset(points=(24, 48), resolution=Resolution(4, 7.0, 12, 6, 8), tol=1e-10,
                       sizing_points=24, residual_limit=1e-3,
                       grid_safety=3.0, quadrature_safety=2.0, residual_weight=1.0),
    "fine": Preset(points=(48, 96), resolution=Resolution(6, 7.0, 24, 10, 12),
                   resolution_3d=Resolution(6, 7.0, 16, 6, 12,
                                            strong=Resolution(6, 7.0, 24, 10, 12),
                                            strong_kick=3.0), tol=1e-11,
                   sizing_points=32, residual_limit=1e-4,
                   grid_safety=3.0, quadrature_safety=2.0, residual_weight=1.0),
}


def refined(res: Resolution) -> Resolution:
    """The quadrature used to estimate the quadrature error of ``res`` (and of its rule for
    strong pairs, ``res.strong``)."""
    return Resolution(res.partner + 2, res.partner_range, res.angles + 6, res.impact + 4,
                      res.azimuths + 4,
                      strong=None if res.strong is None else refined(res.strong),
                      strong_kick=res.strong_kick)


def resolve_preset(name, overrides: dict) -> Preset:
    """The preset ``name`` (or a Preset) with ``overrides`` applied: ``points`` (int or tuple),
    any field of :class:`Preset` or of :class:`Resolution`.  Unknown options raise."""
    if isinstance(name, Preset):
        p = name
    else:
        if name not in PRESETS:
            raise SolverError(f"preset = {name!r}: allowed are {', '.join(PRESETS)}")
        p = PRESETS[name]
    overrides = dict(overrides)
    res_keys = {k: overrides.pop(k) for k in list(overrides) if k in Resolution.__dataclass_fields__}
    if res_keys:
        # an explicit quadrature size holds in every dimension and for every pair
        res_keys.setdefault("strong", None)
        p = replace(p, resolution=replace(p.resolution, **res_keys),
                    resolution_3d=(None if p.resolution_3d is None
                                   else replace(p.resolution_3d, **res_keys)))
    if "points" in overrides and overrides["points"] is not None:
        pts = overrides.pop("points")
        pts = (int(pts),) if np.isscalar(pts) else tuple(int(x) for x in pts)
        if any(x < MIN_POINTS for x in pts):
            raise SolverError(f"points = {pts}: each grid needs at least {MIN_POINTS} points")
        p = replace(p, points=pts)
    overrides.pop("points", None)
    for k in list(overrides):
        if k in Preset.__dataclass_fields__ and overrides[k] is not None:
            p = replace(p, **{k: overrides.pop(k)})
    if overrides:
        raise SolverError(f"unknown solver option(s): {', '.join(overrides)}")
    return p


#: [grid] scene keys -> solver option names
_SCENE_KEYS = {"points": "points", "tail_depth": "tail_depth", "c_max": "c_max",
               "tolerance": "tol", "randomisations": "randomisations",
               "max_iterations": "max_iterations", "seed": "lattice_seed"}


def scene_options(scene, preset=None, points=None, **given) -> tuple[str, dict]:
    """The preset name and solver options for ``scene``: explicit arguments first, then the
    scene's ``[grid]`` table, then the preset's defaults.  ``points`` scales the preset's grid
    family so that its coarser grid has that many points (the command line's ``--points``)."""
    table = dict(getattr(scene, "grid", {}) or {})
    preset = preset or table.get("preset", "standard")
    if not isinstance(preset, Preset) and preset not in PRESETS:
        raise SolverError(f"preset = {preset!r}: allowed are {', '.join(PRESETS)}")
    over = {k: v for k, v in given.items() if v is not None}
    if points is not None:
        if points < MIN_POINTS:
            raise SolverError(f"points = {points}: each grid needs at least {MIN_POINTS} points")
        base = resolve_preset(preset, {}).points
        over["points"] = tuple(points * x // base[0] for x in base)
    for key, name in _SCENE_KEYS.items():
        if key in table and name not in over:
            over[name] = table[key]
    return preset, over
