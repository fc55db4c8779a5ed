"""Plan of a scene: which representation and which operators the grid solver builds.

A scene is analysed once; only what it needs is built (DESIGN.md "Model only what a scene
requires"): homogeneous isotropic scenes use one radial grid per species; the collision pairs
are the ordered species pairs (one species: no cross term); the Fokker-Planck operator exists
only with a bath; spatial scenes are particle-only.
"""
import json

import numpy as np


def make_plan(scene) -> dict:
    """JSON-ready description of the representation and operators for ``scene``."""
    S = scene.n_species
    pairs = [f"J_{i + 1}{j + 1}" for i in range(S) for j in range(S)]
    recipe = scene.bath.recipe
    if recipe == "none":
        bath = "none: no Fokker-Planck operator (freely cooling; grid solver not available, "\
               "use dsmc-check)"
    elif recipe == "white_noise":
        bath = ("white noise: diffusion D_i = xi_i^2/2, no friction (Fokker-Planck in point "
                "values, fourth-order differences)")
    else:
        bath = (f"recipe {recipe}: friction beta_i = {np.round(scene.friction, 6).tolist()}, "
                f"diffusion D_i = {np.round(scene.diffusion, 6).tolist()} "
                "(Fokker-Planck in point values, fourth-order differences; bath Maxwellian exact)")
    elastic = bool(np.all(scene.restitution == 1.0))
    return {
        "representation": f"radial grid per species, isotropic f_i(|v|), d = {scene.dimension}",
        "species": S,
        "collision_pairs": pairs,
        "cross_terms": S > 1,
        "bath": bath,
        "elastic": elastic,
        "spatial": False,
        "methods": ["closure", "grid", "dsmc"] if recipe != "none" else ["dsmc"],
    }


def describe(scene) -> str:
    """Human-readable plan (``kinetic plan SCENE``)."""
    p = make_plan(scene)
    lines = [f"scene {scene.name}"]
    for k, v in p.items():
        lines.append(f"  {k:<16} {json.dumps(v) if not isinstance(v, str) else v}")
    return "\n".join(lines)
