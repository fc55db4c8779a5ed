"""Execute the notebooks of ``notebooks/`` in small mode (their cells assert the key numbers).

Each notebook is run from its paired jupytext text form is not needed: the committed ``.ipynb`` is
executed by nbclient in a kernel of the *current* interpreter (ipykernel's ``python3`` spec,
whose ``python`` argv jupyter_client replaces with ``sys.executable``), with
``KINETIC_NOTEBOOK_SIZE=small``, one numba thread and the Agg backend.  A missing jupyter stack
(nbclient, nbformat, ipykernel, jupytext) skips these tests.  The ``.ipynb`` files must be
output-free and in sync with their ``.py`` (percent) pairs.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

NB_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(p.name for p in NB_DIR.glob("0*.ipynb"))
EXPECTED = ["01_closure_vs_grid.ipynb", "02_paper_dsmc_parameters.ipynb", "03_velocity_pdfs.ipynb",
            "04_bath_time.ipynb", "05_beyond_dsmc.ipynb", "06_clustering.ipynb",
            "07_gravity_wall.ipynb", "08_relaxation_and_cooling.ipynb", "09_anisotropic.ipynb"]

nbformat = pytest.importorskip("nbformat")


def _kernel_available() -> bool:
    try:
        import ipykernel  # noqa: F401
        import nbclient  # noqa: F401
        from jupyter_client.kernelspec import KernelSpecManager

        spec = KernelSpecManager().get_kernel_spec("python3")
    except Exception:  # noqa: BLE001 - any missing piece of the stack: skip
        return False
    return bool(spec.argv)


def test_all_notebooks_present():
    assert NOTEBOOKS == EXPECTED


@pytest.mark.parametrize("name", EXPECTED)
def test_notebook_stripped_and_paired(name):
    jupytext = pytest.importorskip("jupytext")
    nb = nbformat.read(NB_DIR / name, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.get("outputs") and cell.get("execution_count") is None, \
                f"{name}: outputs not stripped (run jupytext --sync / nbstripout)"
    text = jupytext.read(NB_DIR / name.replace(".ipynb", ".py"))
    src_nb = [c.source for c in nb.cells]
    src_py = [c.source for c in text.cells]
    assert src_nb == src_py, f"{name} and its .py pair differ: run `jupytext --sync notebooks/*.py`"


#: notebooks whose small mode takes minutes on 2 cores (the spatial DSMC, the relaxation runs):
#: executed in the slow tier
SLOW_NOTEBOOKS = {"06_clustering.ipynb", "07_gravity_wall.ipynb",
                  "08_relaxation_and_cooling.ipynb", "09_anisotropic.ipynb"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.slow] if n in SLOW_NOTEBOOKS
                                               else []) for n in EXPECTED])
def test_notebook_executes_small(name, monkeypatch, tmp_path):
    if not _kernel_available():
        pytest.skip("jupyter stack (nbclient, ipykernel, python3 kernel spec) not available")
    from nbclient import NotebookClient

    monkeypatch.setenv("KINETIC_NOTEBOOK_SIZE", "small")
    monkeypatch.setenv("KINETIC_FIGURE_DIR", str(tmp_path))  # keep the committed figures
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("NUMBA_NUM_THREADS", os.environ.get("NUMBA_NUM_THREADS", "1"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", os.environ.get("NUMBA_CACHE_DIR", "/tmp/numba_cache"))
    # the kernel must import this checkout: put the repository first on its path
    repo = str(NB_DIR.parent)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [repo] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    nb = nbformat.read(NB_DIR / name, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(NB_DIR)}})
    t0 = time.perf_counter()
    client.execute()
    wall = time.perf_counter() - t0
    sys.stderr.write(f"{name}: {wall:.1f} s\n")
    figure = tmp_path / name.replace(".ipynb", ".png")
    assert figure.exists() and figure.stat().st_mtime > time.time() - wall - 5
