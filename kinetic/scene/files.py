"""Scene files: the built-in scenes (package data), loading a TOML file or a built-in name, and
writing a scene back as TOML."""
from __future__ import annotations

import os
import re
import tomllib
from importlib import resources
from pathlib import Path

from ..errors import SceneError
from .model import Scene

__all__ = ["DEFAULT_SCENE", "builtin_dir", "builtin_scenes", "load_scene", "parse_toml"]

DEFAULT_SCENE = "paper_default"


def builtin_dir():
    """The folder of the built-in scenes and sweeps (package data)."""
    return resources.files("kinetic").joinpath("scenes")


def builtin_scenes() -> dict[str, str]:
    """Built-in scene names mapped to their one-line descriptions (kinetic/scenes/*.toml;
    files whose name contains "sweep" are built-in sweeps, not scenes)."""
    out = {}
    for entry in sorted(builtin_dir().iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml") and "sweep" not in entry.name:
            try:
                desc = tomllib.loads(entry.read_text(encoding="utf-8")).get("description", "")
            except tomllib.TOMLDecodeError:
                desc = "(unreadable)"
            out[entry.name[:-5]] = " ".join(str(desc).split())
    return out


def parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{where}: not valid TOML ({' '.join(str(exc).split())})") from None


def load_scene(path_or_name: str | os.PathLike | None = None) -> Scene:
    """Load a scene from a TOML file path or a built-in name (None: :data:`DEFAULT_SCENE`)."""
    if isinstance(path_or_name, Scene):
        return path_or_name
    if path_or_name is None:
        path_or_name = DEFAULT_SCENE
    p = Path(os.fspath(path_or_name))
    key = str(path_or_name)
    if not p.is_file() and re.fullmatch(r"[A-Za-z0-9_\-]+", key):
        entry = builtin_dir().joinpath(f"{key}.toml")
        if entry.is_file():
            return Scene.from_dict(parse_toml(entry.read_text(encoding="utf-8"), f"built-in scene {key}"),
                          key)
        raise SceneError(f"scene = {key!r}: no such file or built-in scene; built-ins: "
                         f"{', '.join(builtin_scenes())}")
    if p.is_dir():
        raise SceneError(f"scene = {key!r}: is a folder; give a scene TOML file or a built-in "
                         "name (see `kinetic scenes`)")
    if not p.is_file():
        raise SceneError(f"scene = {key!r}: no such file")
    try:
        raw = p.read_bytes()
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(f"scene file {key}: not valid TOML (not UTF-8 text)") from None
    except OSError as exc:
        raise SceneError(f"scene file {key}: cannot read ({exc.strerror})") from None
    return Scene.from_dict(parse_toml(text, f"scene file {key}"), p.stem)
