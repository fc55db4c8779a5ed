"""CLI (foundation commands) through subprocesses and in-process main()."""
import os
import subprocess
import sys

import pytest

from kinetic import cli
from kinetic.dataset import open_dataset
from kinetic.scene import builtin_scenes


def run(*args, cwd=None):
    env = dict(os.environ, NUMBA_CACHE_DIR=os.environ.get("NUMBA_CACHE_DIR", "/tmp/numba_cache"))
    return subprocess.run([sys.executable, "-m", "kinetic", *args], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=120)


def test_closure_paper_default(tmp_path):
    out = tmp_path / "c.nc"
    r = run("closure", "paper_default", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "T_1/T_2" in r.stdout and "light" in r.stdout and "heavy" in r.stdout
    ds = open_dataset(out)
    assert ds.attrs["method"] == "closure" and int(ds["status"]) == 0
    info = run("info", str(out))
    assert info.returncode == 0 and "T_1/T_2" in info.stdout


@pytest.mark.parametrize("args,field", [
    (["closure", "no_such_scene"], "no_such_scene"),
    (["closure", "paper_fig2", "--set", "collisions.restitution=1.5"], "collisions.restitution"),
    (["closure", "paper_fig2", "--set", "species[0].mass=-1"], "species[0].mass"),
    (["closure", "paper_fig2", "--set", "bath.recipe=none"], "bath.recipe"),
    (["info", "missing.nc"], "missing.nc"),
    (["plan", "paper_fig2", "--set", "system.dimension=4"], "system.dimension"),
])
def test_bad_input_exits_2_with_one_line(args, field):
    r = run(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and field in lines[0], r.stderr


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("this is = = not toml\n")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[system]\ndimension = 2\nsize = 3\n")
    for path, field in ((bad, "not valid TOML"), (unknown, "system.size")):
        r = run("closure", str(path))
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and field in r.stderr
    r = run("info", str(bad))
    assert r.returncode == 2 and r.stderr.startswith("error: ")


def test_scenes_and_table():
    r = run("scenes")
    assert r.returncode == 0
    for name in builtin_scenes():
        assert name in r.stdout
    r = run("scenes", "--show", "spheres_3d")
    assert r.returncode == 0 and "dimension = 3" in r.stdout
    r = run("closure", "paper_fig2", "--mass-ratio", "0.1,0.5", "--alpha", "0.5,0.9", "--markdown")
    assert r.returncode == 0 and r.stdout.count("\n| 0.") == 2


def test_main_without_command_and_plan(capsys):
    assert cli.main([]) == 2
    assert cli.main(["plan", "paper_fig2"]) == 0
    out = capsys.readouterr().out
    assert "radial grid per species" in out and "J_12" in out
