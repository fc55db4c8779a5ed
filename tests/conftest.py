"""Test tiers and shared settings.

Tiers: ``unit`` (operators, kernels, parsing, I/O, command line: tiny sizes, seconds), ``physics``
(invariants and cross-checks of whole methods on small systems, still fast), ``slow`` (the
expensive physics checks; deselected by default, run by ``pytest -m slow`` and by CI when time
allows).  A test module declares ``pytestmark = pytest.mark.physics``; everything else that is not
``slow`` is ``unit``.  ``pytest -m unit`` or ``pytest -m physics`` selects one tier.

Helper modules of the tests live in ``tests/regression`` and ``tests/benchmarks`` (packages
importable from the tests as ``regression.record``, ``benchmarks.extremes``).
"""
from __future__ import annotations

import os
import tempfile

import pytest

os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(tempfile.gettempdir(), "kinetic-numba-cache"))
os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if not any(item.get_closest_marker(m) for m in ("physics", "slow")):
            item.add_marker(pytest.mark.unit)
