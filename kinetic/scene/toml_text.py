"""TOML text of a scene's TOML-shaped dict (the standard library reads TOML but does not write it)."""
from __future__ import annotations

import json

__all__ = ["to_toml"]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(d: dict) -> str:
    """TOML text of a scene's TOML-shaped dict (tables first, then the [[species]] array)."""
    lines = []
    for k in ("name", "description"):
        if k in d:
            lines.append(f"{k} = {_toml_value(d[k])}")
    for table in ("system", "collisions", "bath", "grid", "dsmc", "space", "initial"):
        if table in d:
            lines += _table_lines(table, d[table])
    for sp in d.get("species", []):
        lines.append("\n[[species]]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in sp.items()]
    return "\n".join(lines) + "\n"


def _table_lines(name: str, table: dict) -> list[str]:
    lines = [f"\n[{name}]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for k, v in table.items():
        if isinstance(v, dict):
            lines += _table_lines(f"{name}.{k}", v)
    return lines
