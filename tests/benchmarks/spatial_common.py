"""Shared helpers of the spatial DSMC benchmarks (scenes built from plain parameters)."""
from __future__ import annotations

from kinetic.scene import Scene


def box_scene(alpha, rate, box=10.0, numbers=(50, 50), masses=(0.5, 5.0), collision_time=None,
              dsmc=None, rule=None, name="box"):
    """A 2-D periodic box with a recipe-2 bath at T_b = 1 (optional hard-disk mean free time
    ``collision_time`` rescaling the kinetic density, [dsmc] settings and collision rule)."""
    d = {"name": name, "system": {"dimension": 2}, "space": {"box": [box, box]},
         "species": [{"name": "light", "mass": masses[0], "diameter": 1.0, "number": numbers[0]},
                     {"name": "heavy", "mass": masses[1], "diameter": 1.0,
                      "number": numbers[1]}],
         "collisions": {"restitution": alpha},
         "bath": {"recipe": 2, "rate": rate, "temperature": 1.0}}
    if collision_time:
        d["system"]["collision_time"] = collision_time
    if dsmc:
        d["dsmc"] = dict(dsmc)
    if rule:
        d["collisions"].update(rule)
    return Scene.from_dict(d)


def homogeneous_twin(sc):
    """The homogeneous scene with the spatial scene's kinetic densities."""
    d = sc.to_dict()
    d.pop("space")
    d["system"].pop("collision_time", None)
    for sp, n in zip(d["species"], sc.densities):
        sp.pop("number", None)
        sp["density"] = float(n)
    d["name"] = sc.name + "_homogeneous"
    return Scene.from_dict(d)


def fmt(x, e):
    return f"{x:.5f} +- {e:.5f}"
