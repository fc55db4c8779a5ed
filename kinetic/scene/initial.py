"""The ``[initial]`` table: the start of time-dependent methods (relaxation, DSMC).

``temperatures = [T_1, ..., T_S]`` starts from Maxwellians at these partial temperatures;
``from = "previous.nc"`` from the final state of an earlier output; ``axis_temperatures`` (S
lists of d numbers) and ``drift`` (S lists of d velocities) give anisotropic or drifting
starts.  Without the table a method starts from its own default (the bath temperature).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..errors import SceneError
from .checks import check_keys, check_number, field_error

__all__ = ["Initial", "parse_initial", "initial_to_dict", "INITIAL_KEYS"]

INITIAL_KEYS = ("temperatures", "from", "axis_temperatures", "drift")


@dataclass(frozen=True)
class Initial:
    """Initial state: partial temperatures, a source file, per-axis temperatures, drifts."""

    temperatures: tuple[float, ...] | None = None
    source: str | None = None
    axis_temperatures: tuple[tuple[float, ...], ...] | None = None
    drift: tuple[tuple[float, ...], ...] | None = None

    @property
    def anisotropic(self) -> bool:
        """True for a start that an isotropic f_i(|v|) cannot hold."""
        if self.drift is not None and any(any(u != 0 for u in row) for row in self.drift):
            return True
        return self.axis_temperatures is not None and any(
            len(set(row)) > 1 for row in self.axis_temperatures)


def _vector(raw, n: int, where: str, lo=None, lo_open=True) -> tuple[float, ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) != n:
        raise field_error(where, raw, f"need a list of {n} numbers")
    return tuple(check_number(v, f"{where}[{k}]", lo=lo, lo_open=lo_open)
                 for k, v in enumerate(raw))


def _matrix(raw, S: int, dim: int, where: str, lo=None) -> tuple[tuple[float, ...], ...]:
    if not isinstance(raw, (list, tuple)) or len(raw) != S:
        raise field_error(where, raw, f"need {S} lists (one per species) of {dim} numbers")
    return tuple(_vector(row, dim, f"{where}[{i}]", lo=lo) for i, row in enumerate(raw))


def parse_initial(raw, n_species: int, dim: int) -> Initial | None:
    """The ``[initial]`` table (None when absent)."""
    if raw is None:
        return None
    check_keys(raw, INITIAL_KEYS, "initial")
    source = raw.get("from")
    if source is not None and (not isinstance(source, str) or not source.strip()):
        raise field_error("initial.from", source, "must be the path of an earlier output file")
    if source is not None and len(raw) > 1:
        raise SceneError("initial: 'from' starts from a file; give no other key with it")
    temps = raw.get("temperatures")
    if temps is not None:
        temps = _vector(temps, n_species, "initial.temperatures", lo=0.0)
    axis = raw.get("axis_temperatures")
    if axis is not None:
        if temps is not None:
            raise SceneError("initial: give temperatures or axis_temperatures, not both")
        axis = _matrix(axis, n_species, dim, "initial.axis_temperatures", lo=0.0)
    drift = raw.get("drift")
    if drift is not None:
        drift = _matrix(drift, n_species, dim, "initial.drift")
    return Initial(temps, source, axis, drift)


def initial_to_dict(initial: Initial) -> dict[str, Any]:
    """TOML-shaped ``[initial]`` table that :func:`parse_initial` reads back."""
    d: dict[str, Any] = {}
    if initial.source is not None:
        d["from"] = initial.source
    if initial.temperatures is not None:
        d["temperatures"] = list(initial.temperatures)
    if initial.axis_temperatures is not None:
        d["axis_temperatures"] = [list(r) for r in initial.axis_temperatures]
    if initial.drift is not None:
        d["drift"] = [list(r) for r in initial.drift]
    return d
