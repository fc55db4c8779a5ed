"""The architecture holds: no import cycles, the library never imports the command line,
modules and functions stay small, and a new method needs one module plus one registry entry."""
from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("kinetic", "dsmc_check")
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def _resolve(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph() -> dict[str, set[str]]:
    """Module -> project modules it imports anywhere in its source (function level included)."""
    mods = _modules()
    graph = {m: set() for m in mods}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(mod, is_pkg, node)
                targets = [f"{base}.{a.name}" for a in node.names] + [base]
            for t in targets:
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != mod and not mod.startswith(t + "."):
                    graph[mod].add(t)
    return graph


def _cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def _is_cli(mod: str) -> bool:
    return mod == "kinetic.cli" or mod.startswith("kinetic.cli.") or mod == "dsmc_check.cli" \
        or mod.endswith("__main__")


def test_no_import_cycles():
    assert _cycles(import_graph()) == []


def test_graph_sees_function_level_imports():
    """The graph is built from every import statement, so a hidden cycle would be found."""
    g = import_graph()
    assert "kinetic.methods.grid" in g["kinetic.methods.grid_run"]   # a function-level import
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]


def test_library_never_imports_the_cli():
    bad = {m: sorted(t for t in deps if _is_cli(t))
           for m, deps in import_graph().items() if not _is_cli(m)}
    assert {m: d for m, d in bad.items() if d} == {}


def _stated_exception(text: str) -> bool:
    doc = text.split('"""')[1] if text.startswith('"""') else ""
    return "longer than" in doc and "because" in doc


def test_modules_and_functions_are_small():
    big, long_functions = [], []
    for mod, path in _modules().items():
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES and not _stated_exception(text):
            big.append(f"{mod} ({len(text.splitlines())} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES and not _stated_exception(text):
                    long_functions.append(f"{mod}.{node.name} ({n} lines)")
    assert big == [] and long_functions == []


def test_every_module_says_what_it_holds():
    missing = [m for m, p in _modules().items()
               if not (ast.get_docstring(ast.parse(p.read_text())) or "").strip()]
    assert missing == []


# --------------------------------------------------------------------- a method in one place
def fake_run(scene, preset=None, progress=None):
    """A stand-in method: the closure's temperatures scaled by 1.01, with an error bar."""
    from kinetic.closure_output import closure_dataset
    ds = closure_dataset(scene)
    ds.attrs["method"] = "fake"
    for v in ("temperature", "temperature_ratio"):
        if v in ds:
            ds[v] = ds[v] * 1.01
            ds[v + "_error"] = ds[v] * 0.001
    return ds


@pytest.fixture
def fake_method():
    from kinetic.methods import METHODS, Method, register
    register(Method("fake", f"{__name__}:fake_run", "a test method",
                    options=("preset", "progress"), uncertainty=("_error",),
                    uncertainty_text="<name>_error of the fake method",
                    style=dict(ls=":", marker="x", label="fake method")))
    yield "fake"
    METHODS.pop("fake")


def test_a_new_method_appears_in_compare_sweep_and_plot(fake_method, tmp_path):
    import kinetic
    from kinetic.compare import compare
    from kinetic.engines import SerialEngine
    from kinetic.plot import plot_dataset
    from kinetic.sweep import run_sweep, sweep_from_dict

    scene = kinetic.load_scene("paper_default")
    ds = kinetic.solve(scene, method="fake")
    assert ds.attrs["method"] == "fake"
    cmp = compare(scene, methods=["closure", "fake"])
    assert list(cmp["method"].values) == ["closure", "fake"]
    ratio = cmp["temperature_ratio"].values
    assert ratio[1] == pytest.approx(1.01 * ratio[0], rel=1e-12)
    se = cmp["temperature_stderr"].sel({"method": "fake"}).values
    assert np.all(np.isfinite(se)) and np.all(se > 0)
    sw = sweep_from_dict({"scene": "paper_default", "methods": ["fake"],
                          "axes": [{"path": "alpha", "values": [0.5, 0.9]}]})
    out, summ = run_sweep(sw, tmp_path / "s.nc", engine=SerialEngine(), progress=False)
    assert summ.failed == 0
    assert np.all(np.isfinite(out["temperature_ratio"].values))
    paths = plot_dataset(cmp, tmp_path / "cmp")
    assert paths and all(Path(p).stat().st_size > 0 for p in paths)
