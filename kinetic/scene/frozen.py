"""An immutable, hashable mapping for the free-form settings tables ([grid], [dsmc])."""
from __future__ import annotations

from collections.abc import Mapping

__all__ = ["FrozenMap"]


class FrozenMap(Mapping):
    """An immutable, hashable mapping (used for the optional [grid] and [dsmc] tables)."""

    __slots__ = ("_d",)

    def __init__(self, data: Mapping | None = None):
        object.__setattr__(self, "_d", dict(data or {}))

    def __getitem__(self, key):
        return self._d[key]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def __hash__(self):
        return hash(tuple(sorted(self._d.items())))

    def __eq__(self, other):
        return isinstance(other, Mapping) and dict(self._d) == dict(other)

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMap is immutable")

    def __repr__(self):
        return f"FrozenMap({self._d!r})"
