"""The registry of methods: one :class:`Method` record per way of computing a scene.

``compare``, ``sweep``, ``plot``, the command line and the tests iterate :data:`METHODS`; adding
a method is one module with a ``run(scene, **options) -> xarray.Dataset`` function plus one
:func:`register` call (here for the built-in ones).  Runners are imported only when a method
runs, so the registry is cheap to import.
"""
from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["Method", "METHODS", "register", "get", "names", "applicable"]


def _anything(scene) -> str | None:
    return None


@dataclass(frozen=True)
class Method:
    """How to run a method and how to read and draw its results.

    target: ``"module:function"`` of the runner, ``run(scene, **options) -> Dataset``;
    options: the option names the runner accepts; uncertainty: the variable suffixes combined
    in quadrature into the one-sigma uncertainty of a quantity (empty: no error estimate);
    uncertainty_text: what that uncertainty is, in words; style: matplotlib line style and the
    legend label; compare: part of the default ``kinetic compare`` set; applies: cheap check
    of a scene, None when the method treats it, else the reason it does not.
    """

    name: str
    target: str
    summary: str
    options: tuple[str, ...] = ()
    uncertainty: tuple[str, ...] = ()
    uncertainty_text: str = "none: no error estimate (nan)"
    style: dict = field(default_factory=dict)
    compare: bool = True
    applies: Callable = _anything

    def runner(self):
        """The runner function (imported on first use)."""
        module, func = self.target.split(":")
        return getattr(importlib.import_module(module), func)

    def select(self, options: dict) -> dict:
        """The entries of ``options`` this method accepts (None values dropped)."""
        return {k: v for k, v in options.items() if k in self.options and v is not None}

    def run(self, scene, **options):
        """Run on ``scene`` with the options this method accepts; others are an error."""
        unknown = sorted(k for k, v in options.items() if k not in self.options and v is not None)
        if unknown:
            from ..errors import SolverError
            raise SolverError(f"method {self.name!r}: unknown option(s) {', '.join(unknown)}; "
                              f"allowed: {', '.join(self.options) or 'none'}")
        return self.runner()(scene, **self.select(options))


METHODS: dict[str, Method] = {}


def register(method: Method) -> Method:
    """Add (or replace) a method in the registry."""
    METHODS[method.name] = method
    return method


def get(name: str) -> Method:
    """The registered method ``name`` (SolverError naming the known ones otherwise)."""
    try:
        return METHODS[name]
    except KeyError:
        from ..errors import SolverError
        raise SolverError(f"method = {name!r}: allowed are {', '.join(METHODS)}") from None


def names(compare_only: bool = False) -> tuple[str, ...]:
    """Registered method names (only the default compare set with ``compare_only``)."""
    return tuple(n for n, m in METHODS.items() if m.compare or not compare_only)


def applicable(scene, compare_only: bool = False) -> tuple[str, ...]:
    """The registered methods that treat ``scene`` (``Method.applies``)."""
    return tuple(n for n in names(compare_only) if METHODS[n].applies(scene) is None)


def _closure_applies(scene) -> str | None:
    if scene.space is not None:
        return "a spatial scene: particles only (dsmc)"
    if scene.anisotropic:
        return "the closure is isotropic"
    return None


def _grid_applies(scene) -> str | None:
    if scene.space is not None:
        return "a spatial scene: particles only (dsmc)"
    return None


def _relax_applies(scene) -> str | None:
    if scene.space is not None:
        return "a spatial scene: particles only (dsmc)"
    if scene.anisotropic and scene.dimension != 2:
        return ("anisotropic scene in d = 3: the time relaxation runs on radial grids "
                "(isotropic states) and on the Cartesian grids of d = 2 only")
    return None


register(Method(
    "closure", "kinetic.closure_output:closure_dataset",
    "Maxwellian closure of the energy balance (milliseconds)",
    style=dict(ls="--", marker=None, label="Maxwellian closure"), applies=_closure_applies))
register(Method(
    "grid", "kinetic.methods.grid_run:run",
    "deterministic kinetic solver on radial velocity grids",
    options=("preset", "points", "progress", "tol", "tail_depth", "c_max", "randomisations",
             "max_iterations", "lattice_seed", "allow_large", "start"),
    uncertainty=("_error", "_stderr"),
    uncertainty_text="<name>_error, size of the Richardson correction between the two finest "
                     "grids (in quadrature with the lattice-randomisation spread <name>_stderr "
                     "if computed), taken as one standard error",
    style=dict(ls="-", marker="o", ms=3, label="kinetic grid solver"), applies=_grid_applies))
register(Method(
    "relax", "kinetic.methods.relax_run:run",
    "time relaxation of the homogeneous equation: radial grids (implicit BDF), anisotropic "
    "d = 2 scenes on Cartesian grids (explicit Runge-Kutta on f)",
    options=("time", "output_times", "preset", "progress", "steady_tol", "errors"),
    uncertainty=("_error",),
    uncertainty_text="<name>_error of the time series: 3 x the largest later difference to a "
                     "companion relaxation on a coarser grid, plus the integrator tolerance "
                     "(kinetic.relax_error); the final state's as the steady solver's",
    style=dict(ls="-", marker=None, label="kinetic relaxation"), compare=False,
    applies=_relax_applies))
register(Method(
    "dsmc", "kinetic.methods.dsmc_run:run",
    "direct simulation Monte Carlo (homogeneous or spatial)",
    options=("particles", "time", "seed", "progress"),
    uncertainty=("_stderr",),
    uncertainty_text="<name>_stderr, batch-means standard error",
    style=dict(ls="none", marker="s", ms=3, mfc="none", label="DSMC")))
