"""Scenes: loading, derived quantities, round trips, and one-line errors for every bad input."""
import copy
import dataclasses
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinetic.scene import (DEFAULT_SCENE, Scene, SceneError, angular_b, builtin_scenes,
                           load_scene)

BASE = {
    "system": {"dimension": 2},
    "species": [{"name": "light", "mass": 0.5, "diameter": 1.0, "density": 0.5},
                {"name": "heavy", "mass": 5.0, "diameter": 1.0, "density": 0.5}],
    "collisions": {"restitution": 0.5},
    "bath": {"recipe": 2, "rate": 0.1, "temperature": 1.0},
}


def base():
    return copy.deepcopy(BASE)


def test_builtins_load_and_default():
    names = builtin_scenes()
    for required in ("paper_default", "paper_fig2", "elastic_mass10", "inelastic_alpha02_mass10",
                     "one_species_white_noise", "three_species", "spheres_3d"):
        assert required in names and names[required]
    for n in names:
        s = load_scene(n)
        assert isinstance(s, Scene) and s.name == n
    s = load_scene(None)
    assert s.name == DEFAULT_SCENE == "paper_default"
    assert s.bath.recipe == "2" and s.bath.rate == pytest.approx(0.1)
    assert s.bath_temperature == 1.0
    np.testing.assert_allclose(s.masses, [0.5, 5.0])
    np.testing.assert_allclose(s.concentrations, [0.5, 0.5])
    assert s.mean_free_time() == pytest.approx(0.16, rel=1e-12)
    assert load_scene("three_species").n_species == 3
    assert load_scene("spheres_3d").dimension == 3


def test_collision_time_rescales_densities_keeping_concentrations():
    d = base()
    d["species"][0]["density"] = 0.2
    d["species"][1]["density"] = 0.6
    plain = Scene.from_dict(d)
    d["system"]["collision_time"] = 0.05
    scaled = Scene.from_dict(d)
    assert scaled.mean_free_time() == pytest.approx(0.05, rel=1e-12)
    np.testing.assert_allclose(scaled.concentrations, [0.25, 0.75], rtol=1e-14)
    # the rate is linear in the densities
    ratio = plain.mean_free_time() / 0.05
    np.testing.assert_allclose(scaled.densities, plain.densities * ratio, rtol=1e-13)


def test_mean_free_time_against_monte_carlo():
    """1/tau_c = sum_i x_i sum_j n_j sigma_ij^(d-1) B_1 <|g_ij|> with <|g|> sampled."""
    rng = np.random.default_rng(3)
    for dim in (2, 3):
        d = base()
        d["system"]["dimension"] = dim
        d["species"][1]["diameter"] = 2.0
        d["species"][0]["density"] = 0.3
        s = Scene.from_dict(d)
        N = 400_000
        rate = 0.0
        x, n, m, sig = s.concentrations, s.densities, s.masses, s.sigma
        for i in range(2):
            for j in range(2):
                v1 = rng.normal(0, math.sqrt(1 / m[i]), (N, dim))
                v2 = rng.normal(0, math.sqrt(1 / m[j]), (N, dim))
                g = np.linalg.norm(v1 - v2, axis=1).mean()
                rate += x[i] * n[j] * sig[i, j] ** (dim - 1) * angular_b(1, dim) * g
        assert s.mean_free_time() == pytest.approx(1 / rate, rel=5e-3)


def test_angular_integrals():
    assert angular_b(1, 2) == pytest.approx(2.0)
    assert angular_b(1, 3) == pytest.approx(math.pi)
    assert angular_b(3, 2) == pytest.approx(4 / 3)
    assert angular_b(3, 3) == pytest.approx(math.pi / 2)


def test_derived_bath_coefficients():
    d = base()
    s2 = Scene.from_dict(d)
    np.testing.assert_allclose(s2.friction, [0.1, 0.1])
    np.testing.assert_allclose(s2.diffusion, 0.1 / s2.masses)
    d["bath"] = {"recipe": 1, "rate": 0.2, "temperature": 2.0}
    s1 = Scene.from_dict(d)
    np.testing.assert_allclose(s1.friction, 0.2 / s1.masses)
    np.testing.assert_allclose(s1.diffusion, 0.2 * 2.0 / s1.masses ** 2)
    d["bath"] = {"recipe": "white_noise", "noise": [1.0, 3.0]}
    sw = Scene.from_dict(d)
    np.testing.assert_allclose(sw.friction, [0, 0])
    np.testing.assert_allclose(sw.diffusion, [0.5, 1.5])
    assert sw.bath_temperature == 1.0
    d["bath"] = {"recipe": "none"}
    sn = Scene.from_dict(d)
    np.testing.assert_allclose(sn.diffusion, [0, 0])
    np.testing.assert_allclose(s2.sigma, [[1, 1], [1, 1]])


def test_frozen_and_fresh_arrays():
    s = load_scene("paper_fig2")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.dimension = 3
    m = s.masses
    m[0] = 99.0
    assert s.masses[0] == 0.5
    assert s.masses.dtype == np.float64 and s.restitution.shape == (2, 2)
    hash(s)


def test_round_trips(tmp_path):
    for name in builtin_scenes():
        s = load_scene(name)
        assert Scene.from_dict(s.to_dict(), name=s.name) == s
        p = tmp_path / f"{name}.toml"
        p.write_text(s.to_toml())
        s2 = load_scene(p)
        assert s2.to_dict() == s.to_dict()
        import json
        assert json.loads(s.to_json()) == json.loads(s2.to_json())


def test_with_field():
    s = load_scene("paper_default")
    a = s.with_field("collisions.restitution", 0.8)
    assert np.all(a.restitution == 0.8) and np.all(s.restitution == 0.5)
    assert s.with_field("alpha", 0.3).restitution[0, 1] == 0.3
    assert s.with_field("bath.rate", 0.5).bath.rate == 0.5
    assert s.with_field("tau_b", 4.0).bath.rate == pytest.approx(0.25)
    m = s.with_field("species[1].mass", 1.0)
    np.testing.assert_allclose(m.masses, [0.5, 1.0])
    assert m.mean_free_time() == pytest.approx(0.16)     # collision_time kept
    np.testing.assert_allclose(s.with_field("species[heavy].mass", 2.0).masses, [0.5, 2.0])
    np.testing.assert_allclose(s.with_field("mass_ratio", 0.2).masses, [0.5, 2.5])
    assert s.with_field("system.collision_time", 0.5).mean_free_time() == pytest.approx(0.5)
    assert s.with_field("system.dimension", 3).dimension == 3
    w = s.with_fields({"bath.recipe": "white_noise", "bath.noise": [1.0, 2.0]})
    assert w.bath.recipe == "white_noise" and w.bath.rate == 0.0
    with pytest.raises(SceneError, match="restitution"):
        s.with_field("alpha", 1.5)
    with pytest.raises(SceneError, match="unknown field"):
        s.with_field("bogus.path", 1)
    with pytest.raises(SceneError, match=r"species\[7\]"):
        s.with_field("species[7].mass", 1)


# ---------------------------------------------------------------- bad input, one class each
def _set(path, value):
    def f(d):
        node = d
        keys = path.split("/")
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = keys[-1]
        if value is _DELETE:
            del node[int(last) if isinstance(node, list) else last]
        elif isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return f


_DELETE = object()
BAD = [
    # (mutation, substring the message must contain (the field), substring of value/range)
    (_set("colour", "red"), "colour", "allowed keys"),
    (_set("system/temperature", 1.0), "system.temperature", "allowed keys"),
    (_set("species/0/charge", 1.0), "species[0].charge", "allowed keys"),
    (_set("bath/strength", 1.0), "bath.strength", "allowed keys"),
    (_set("collisions/friction", 1.0), "collisions.friction", "allowed keys"),
    (_set("species", _DELETE), "species", "at least one"),
    (_set("species", []), "species", "non-empty"),
    (_set("species/0/mass", _DELETE), "species[0].mass", "missing"),
    (_set("species/0/mass", -1.0), "species[0].mass", "(0, inf)"),
    (_set("species/1/mass", 0.0), "species[1].mass", "(0, inf)"),
    (_set("species/1/diameter", -0.5), "species[1].diameter", "(0, inf)"),
    (_set("species/0/density", 0), "species[0].density", "(0, inf)"),
    (_set("species/0/density", -2.0), "species[0].density", "-2.0"),
    (_set("collisions/restitution", 1.2), "collisions.restitution", "(0, 1]"),
    (_set("collisions/restitution", 0.0), "collisions.restitution", "(0, 1]"),
    (_set("collisions/restitution", -0.3), "collisions.restitution", "-0.3"),
    (_set("collisions/restitution", [[0.5, 0.6], [0.7, 0.5]]), "collisions.restitution",
     "symmetric"),
    (_set("collisions/restitution", [[0.5, 1.6], [1.6, 0.5]]), "collisions.restitution[0][1]",
     "(0, 1]"),
    (_set("collisions/restitution", [[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]]),
     "collisions.restitution", "shape"),
    (_set("collisions/restitution", [0.5, 0.5]), "collisions.restitution", "shape"),
    (_set("collisions/restitution", [[0.5], [0.5]]), "collisions.restitution", "shape"),
    (_set("collisions", _DELETE), "collisions.restitution", "missing"),
    (_set("bath/recipe", 3), "bath.recipe", "allowed values"),
    (_set("bath/recipe", "thermostat"), "bath.recipe", "'thermostat'"),
    (_set("bath/recipe", _DELETE), "bath.recipe", "missing"),
    (_set("bath", _DELETE), "bath", "recipe"),
    (_set("bath/rate", -0.1), "bath.rate", "(0, inf)"),
    (_set("bath/rate", _DELETE), "bath.rate", "missing"),
    (_set("bath/temperature", -1.0), "bath.temperature", "(0, inf)"),
    (_set("bath/temperature", 0.0), "bath.temperature", "(0, inf)"),
    (_set("species/0/mass", float("nan")), "species[0].mass", "nan"),
    (_set("species/1/density", float("inf")), "species[1].density", "inf"),
    (_set("collisions/restitution", float("nan")), "collisions.restitution", "nan"),
    (_set("bath/rate", float("inf")), "bath.rate", "finite"),
    (_set("bath/temperature", float("-inf")), "bath.temperature", "-inf"),
    (_set("system/collision_time", float("nan")), "system.collision_time", "nan"),
    (_set("system/collision_time", -0.16), "system.collision_time", "(0, inf)"),
    (_set("system/dimension", 1), "system.dimension", "2 (disks) or 3"),
    (_set("system/dimension", 4), "system.dimension", "4"),
    (_set("system/dimension", 2.5), "system.dimension", "2.5"),
    (_set("system/dimension", "two"), "system.dimension", "'two'"),
    (_set("species/0/mass", "heavy"), "species[0].mass", "not a number"),
    (_set("species/0/mass", True), "species[0].mass", "not a number"),
    (_set("species/1/name", "light"), "species[1].name", "unique"),
    (_set("bath/noise", [1.0, 1.0]), "bath.noise", "white_noise"),
    (_set("grid/points", -3), "grid.points", "points"),
    (_set("grid/colour", 1), "grid.colour", "allowed keys"),
    (_set("dsmc/particles", 0), "dsmc.particles", "particles"),
    (_set("dsmc/seed", 1.5), "dsmc.seed", "integer"),
]


@pytest.mark.parametrize("mutate,field,detail", BAD, ids=[f"{b[1]}-{i}" for i, b in enumerate(BAD)])
def test_bad_input_names_the_field(mutate, field, detail):
    d = base()
    d.setdefault("grid", {})
    d.setdefault("dsmc", {})
    mutate(d)
    with pytest.raises(SceneError) as exc:
        Scene.from_dict(d)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(field) or f"{field} " in msg or f"{field}:" in msg, msg
    assert detail in msg, msg


@pytest.mark.parametrize("bath,field,detail", [
    ({"recipe": "white_noise"}, "bath.noise", "missing"),
    ({"recipe": "white_noise", "noise": [1.0]}, "bath.noise", "length"),
    ({"recipe": "white_noise", "noise": [1.0, -1.0]}, "bath.noise[1]", "[0, inf)"),
    ({"recipe": "white_noise", "noise": [0.0, 0.0]}, "bath.noise", "zero"),
    ({"recipe": "white_noise", "noise": 1.0, "rate": 0.1}, "bath.rate", "only recipes 1 and 2"),
    ({"recipe": "none", "rate": 0.1}, "bath.rate", "only recipes 1 and 2"),
])
def test_bad_white_noise(bath, field, detail):
    d = base()
    d["bath"] = bath
    with pytest.raises(SceneError) as exc:
        Scene.from_dict(d)
    assert str(exc.value).startswith(field) and detail in str(exc.value), str(exc.value)


def test_concentration_needs_collision_time():
    d = base()
    for sp in d["species"]:
        sp["concentration"] = sp.pop("density")
    with pytest.raises(SceneError, match=r"species\[0\]\.concentration"):
        Scene.from_dict(d)
    d["system"]["collision_time"] = 0.2
    assert Scene.from_dict(d).mean_free_time() == pytest.approx(0.2)


def test_not_toml_and_missing_files(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[system\ndimension = 2\n")
    with pytest.raises(SceneError, match="not valid TOML") as exc:
        load_scene(p)
    assert "\n" not in str(exc.value) and str(p) in str(exc.value)
    b = tmp_path / "binary.toml"
    b.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(b)
    with pytest.raises(SceneError, match="no such file"):
        load_scene(tmp_path / "missing.toml")
    with pytest.raises(SceneError, match="built-in"):
        load_scene("no_such_scene")


# ---------------------------------------------------------------- property-based fuzzing
finite_pos = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def valid_scenes(draw):
    S = draw(st.integers(1, 4))
    species = [{"name": f"sp{i}", "mass": draw(finite_pos), "diameter": draw(finite_pos),
                "density": draw(finite_pos)} for i in range(S)]
    if draw(st.booleans()):
        rest = draw(st.floats(min_value=1e-3, max_value=1.0))
    else:
        a = [[0.0] * S for _ in range(S)]
        for i in range(S):
            for j in range(i, S):
                a[i][j] = a[j][i] = draw(st.floats(min_value=1e-3, max_value=1.0))
        rest = a
    recipe = draw(st.sampled_from([1, 2, "1", "2", "white_noise", "none"]))
    bath = {"recipe": recipe, "temperature": draw(finite_pos)}
    if str(recipe) in ("1", "2"):
        bath["rate"] = draw(finite_pos)
    if recipe == "white_noise":
        bath["noise"] = [draw(finite_pos) for _ in range(S)]
    system = {"dimension": draw(st.sampled_from([2, 3]))}
    if draw(st.booleans()):
        system["collision_time"] = draw(finite_pos)
    return {"system": system, "species": species, "collisions": {"restitution": rest},
            "bath": bath}


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenes())
def test_fuzz_valid_round_trip(d):
    s = Scene.from_dict(d, name="fuzz")
    assert Scene.from_dict(s.to_dict()) == s
    if s.collision_time is not None:
        assert s.mean_free_time() == pytest.approx(s.collision_time, rel=1e-10)
    assert np.all(s.densities > 0) and np.isclose(s.concentrations.sum(), 1.0)


junk = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(),
                 st.text(max_size=5), st.lists(st.floats(), max_size=3),
                 st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, path + (i,))
    yield path


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_scenes(), st.data())
def test_fuzz_broken_scenes_raise_only_scene_error(d, data):
    paths = [p for p in _leaves(d) if p]
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        node = d
        try:
            for k in path[:-1]:
                node = node[k]
            action = data.draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "replace":
                node[path[-1]] = data.draw(junk)
            elif action == "delete":
                del node[path[-1]]
            elif isinstance(node, dict):
                node[data.draw(st.text(min_size=1, max_size=6))] = data.draw(junk)
        except (KeyError, IndexError, TypeError):
            pass  # the tree changed under us; keep what we have
    try:
        s = Scene.from_dict(d)
    except SceneError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(s, Scene)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200))
def test_fuzz_raw_text_files(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("fz") / "scene.toml"
    p.write_text(text, encoding="utf-8")
    try:
        load_scene(p)
    except SceneError as exc:
        msg = str(exc)
        # one line that says what is wrong: not TOML, or the field, its value and the range
        assert "\n" not in msg
        assert re.match(r"^(scene file .*: not valid TOML|[\w\[\].]+( = .+)?: \S)", msg), msg


def test_grid_table_names_the_solver_presets_and_representations():
    from kinetic.grid.presets import PRESETS
    from kinetic.plan import REPRESENTATIONS
    from kinetic.scene.parse import GRID_PRESETS, GRID_REPRESENTATIONS
    assert tuple(PRESETS) == GRID_PRESETS and REPRESENTATIONS == GRID_REPRESENTATIONS
    with pytest.raises(SceneError, match="grid.preset"):
        load_scene("paper_default").with_field("grid.preset", "ultra")
