"""Bad input is refused before any work, with one line naming the field, and exit status 2.

The fuzz test drives the command line in-process with generated bad command lines (every line
carries at least one bad element); the methods are replaced by a tripwire, so a bad input that
slipped through to the computation fails the test instead of running it.
"""
from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinetic import cli


class WorkStarted(Exception):
    """Raised by the tripwire: a computation started although the input was bad."""


@pytest.fixture
def tripwire(monkeypatch):
    def trip(*a, **k):
        raise WorkStarted("work started on bad input")
    import kinetic.closure_output
    import kinetic.methods.dsmc_run
    import kinetic.methods.grid
    monkeypatch.setattr(kinetic.methods.grid, "solve", trip)
    monkeypatch.setattr(kinetic.methods.dsmc_run, "runner_for", lambda scene: trip)
    monkeypatch.setattr(kinetic.closure_output, "closure_dataset", trip)
    monkeypatch.setattr(kinetic.closure_output, "closure_table", trip)


def _bad(argv, capsys):
    rc = cli.main(argv)
    err = capsys.readouterr().err
    assert rc == 2, (argv, rc, err)
    assert "Traceback" not in err
    lines = [x for x in err.strip().splitlines() if x.strip()]
    assert lines and lines[-1].startswith(("error:", "kinetic")), (argv, err)
    return lines[-1]


def test_output_paths_checked_before_work(tmp_path, capsys, tripwire):
    afile = tmp_path / "afile"
    afile.write_text("x")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    cases = {str(tmp_path / "out.txt"): ".nc", str(afile / "out.nc"): "is a file",
             str(tmp_path): "folder"}
    if os.geteuid() != 0:  # root writes anywhere
        cases[str(ro / "out.nc")] = "not writable"
    for cmd in ("run", "closure", "compare"):
        for path, words in cases.items():
            assert words in _bad([cmd, "-o", path], capsys)
    assert ".nc" in _bad(["sweep", "small_sweep", "-o", str(tmp_path / "s.txt")], capsys)


def test_grid_sizes_are_checked(capsys, tripwire):
    assert "at least 12" in _bad(["run", "--points", "0"], capsys)
    assert "at least 12" in _bad(["run", "--points", "-5"], capsys)
    assert "allowed range [12, inf)" in _bad(["run", "--set", "grid.points=4"], capsys)


def test_huge_grids_are_refused_with_the_estimate(capsys, monkeypatch):
    line = _bad(["run", "--points", "20000"], capsys)
    assert "TiB" in line and "memory" in line
    monkeypatch.setenv("KINETIC_MAX_MEMORY", "1T")     # the time limit binds first
    line = _bad(["run", "--points", "700"], capsys)
    assert "--allow-large" in line and "would take about" in line


def test_scene_inputs(tmp_path, capsys, tripwire):
    assert "is a folder" in _bad(["run", str(tmp_path)], capsys)
    line = _bad(["run", "--set", "species[5].mass=1"], capsys)
    assert "species index 5 out of range 0..1" in line
    assert "sweep" in _bad(["sweep"], capsys)


def test_status_1_result_does_not_replace_a_good_file(tmp_path):
    """``kinetic run`` with status 1 keeps an existing output and writes beside it."""
    out = tmp_path / "out.nc"
    env = dict(os.environ)
    args = [sys.executable, "-m", "kinetic", "run", "--preset", "quick", "-o", str(out)]
    assert subprocess.run(args, env=env, capture_output=True).returncode == 0
    good = out.read_bytes()
    # a residual limit no quick solve meets makes the status 1
    r = subprocess.run(args[:-2] + ["--set", "grid.tolerance=1e-30", "-o", str(out)], env=env,
                       capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    assert out.read_bytes() == good
    assert (tmp_path / "out.status1.nc").is_file() and "kept the existing" in r.stderr


# ------------------------------------------------------------------------------- fuzz
BAD_SET = ["species[0].mass=-1", "species[1].mass=nan", "species[9].mass=1",
           "collisions.restitution=1.5", "collisions.restitution=0", "alpha=-0.1",
           "bath.rate=-2", "bath.recipe=7", "bath.recipe='none' --set bath.rate=1",
           "system.dimension=4", "system.dimension=2.5", "grid.points=3",
           "grid.bogus=1", "dsmc.particles=0", "bath.temperature=inf", "nonsense.path=1",
           "species[x].mass=1", "species[0].colour=3", "tau_b=0", "mass_ratio=-1",
           "collisions.rule='sometimes'", "space.box=[1]", "initial.temperatures=[1]",
           "bath.noise=[1,1]", "grid.preset='ultra'", "noequals"]
BAD_OPTS = [["--points", "0"], ["--points", "-3"], ["--points", "7"], ["--points", "x"],
            ["--preset", "ultra"], ["-o", "out.txt"], ["-o", "/"], ["--bogus"],
            ["--points", "100000"], ["--set"]]
BAD_SCENES = ["no_such_scene", "../../etc/passwd", "", "a b", "/dev/null", "scene.toml.gz"]


@st.composite
def bad_command_line(draw):
    cmd = draw(st.sampled_from(["run", "closure", "compare", "plan"]))
    argv = [cmd]
    kind = draw(st.sampled_from(["set", "opt", "scene", "mixed"]))
    if kind in ("scene", "mixed"):
        argv.append(draw(st.sampled_from(BAD_SCENES)))
    if kind in ("set", "mixed"):
        for item in draw(st.lists(st.sampled_from(BAD_SET), min_size=1, max_size=3)):
            argv += ["--set"] + item.split(" --set ")[0:1] + \
                (["--set", item.split(" --set ")[1]] if " --set " in item else [])
    if kind == "opt" or (kind == "mixed" and draw(st.booleans())):
        opt = draw(st.sampled_from(BAD_OPTS))
        if cmd not in ("run",) and opt[0] in ("--points",):
            opt = ["--set", "grid.points=3"]
        if cmd == "plan" and opt[0] in ("-o", "--preset"):
            opt = ["--set", "bath.rate=-2"]
        argv += opt
    return argv


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(argv=bad_command_line())
def test_fuzz_bad_command_lines(argv, capsys, tripwire):
    rc = cli.main(argv)
    err = capsys.readouterr().err
    assert rc == 2, (argv, err)
    assert "Traceback" not in err
