"""The command line as promised to users.

* every kind of bad input gives exactly one line on stderr, starting with
  ``phasetumour: error:`` and naming what is wrong, and exit status 2;
* a refused run never touches a file that is already there;
* a real (tiny) run writes the documented HDF5 layout, and ``show`` reads it back;
* Ctrl-C exits with 130 and leaves a valid, consistent file;
* ``list`` shows every shipped scenario with its description.
"""

import contextlib
import io
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

import phasetumour
from phasetumour.commands.cli import main

REPO = Path(__file__).resolve().parent.parent
RUNS = REPO / "runs"
SOURCE = RUNS / "radial-a1-b0.1.toml"
NAME = "radial-a1-b0.1"
PREFIX = "phasetumour: error:"

T_END = 0.02
DT = 0.002
EVERY = 0.01
BOX = 3.0
# Small and fast: about 5000 cells, 10 steps, well under a second once compiled.
TINY = [
    "--t-end", str(T_END),
    "--set", f"output.snapshot_every={EVERY}",
    "--set", "phase_field.h_fine=0.05",
    "--set", "phase_field.epsilon=0.15",
    "--set", "phase_field.h_interior=0.1",
    "--set", "phase_field.h_coarse=0.4",
    "--set", f"phase_field.dt={DT}",
    "--quiet",
]
STEPS = round(T_END / DT)


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Run every test from its own empty directory, so the default ``--out out``
    can never write into the repository."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def scenario(tmp_path):
    """A copy of the shipped radial scenario in tmp_path."""
    path = tmp_path / "radial.toml"
    shutil.copyfile(SOURCE, path)
    return path


def write_variant(tmp_path, edit, name="variant.toml"):
    """The shipped radial scenario with its text passed through ``edit``."""
    text = SOURCE.read_text(encoding="utf-8")
    new = edit(text)
    assert new != text, "the edit did not change the scenario"
    path = tmp_path / name
    path.write_text(new, encoding="utf-8")
    return path


def assert_one_error_line(err, *needles):
    """``err`` is exactly one line ``phasetumour: error: ...`` that names every needle."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    assert err.endswith("\n")
    line = lines[0]
    assert line.startswith(PREFIX), line
    for needle in needles:
        assert str(needle) in line, f"{needle!r} not named in: {line}"
    return line


def refuse(capsys, argv, *needles):
    """``main(argv)`` exits with 2, prints nothing on stdout and one error line naming
    ``needles`` on stderr."""
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert rc == 2, f"exit status {rc}, stderr: {err}"
    assert out == ""
    return assert_one_error_line(err, *needles)


# ------------------------------------------------------------------ bad input, exit 2

# (id, edit of the scenario text, needles the message must contain)
FILE_CASES = [
    ("bad-toml-syntax", lambda t: t.replace("[model]", "[model"), ["variant.toml", "invalid TOML"]),
    ("unknown-key", lambda t: t.replace("gamma = 0.0", "gamma = 0.0\ncolour = 1"),
     ["model.colour", "unknown key"]),
    ("unknown-table", lambda t: t + "\n[extras]\nfoo = 1\n", ["extras", "unknown table"]),
    ("missing-key", lambda t: t.replace("Q = 1.5\n", ""), ["model.Q", "missing"]),
    ("missing-table", lambda t: t[: t.index("[output]")], ["output", "missing"]),
    ("wrong-type", lambda t: t.replace("alpha = 1.0", 'alpha = "one"'),
     ["model.alpha", "number", "one"]),
    ("out-of-range", lambda t: t.replace("alpha = 1.0", "alpha = -1.0"),
     ["model.alpha", "-1.0"]),
    ("h-fine-above-h-interior", lambda t: t.replace("h_fine = 0.024", "h_fine = 0.06"),
     ["phase_field.h_fine", "h_interior", "0.06"]),
    ("dt-too-large", lambda t: t.replace("dt = 0.001", "dt = 0.06"),
     ["phase_field.dt", "0.06", "strictly monotone only when dt < epsilon^2/b"]),
    ("shape-outside-box", lambda t: t.replace("radius = 1.5", "radius = 3.5"),
     ["initial.radius", "box"]),
]


@pytest.mark.parametrize("edit, needles", [c[1:] for c in FILE_CASES],
                         ids=[c[0] for c in FILE_CASES])
def test_bad_scenario_file(tmp_path, capsys, edit, needles):
    path = write_variant(tmp_path, edit)
    refuse(capsys, ["run", path, "--quiet"], *needles)
    assert not (tmp_path / "out").exists()


def test_missing_scenario_file(tmp_path, capsys):
    refuse(capsys, ["run", tmp_path / "no-such-scenario.toml"], "no-such-scenario.toml")


# (id, extra arguments after `run FILE`, needles)
ARG_CASES = [
    ("set-malformed", ["--set", "nonsense"], ["nonsense"]),
    ("set-malformed-dotted", ["--set", "a.b.c=1"], ["a.b.c=1"]),
    ("set-unknown-key", ["--set", "phase_field.colour=1"], ["phase_field.colour", "unknown"]),
    ("set-unknown-top-key", ["--set", "colour=1"], ["colour", "unknown"]),
    ("set-wrong-type", ["--set", "model.alpha=abc"], ["model.alpha", "abc"]),
    ("set-out-of-range", ["--set", "model.Q=-2"], ["model.Q", "-2"]),
    ("set-h-fine", ["--set", "phase_field.h_fine=0.06"], ["phase_field.h_fine", "h_interior"]),
    ("set-dt", ["--set", "phase_field.dt=0.06"],
     ["phase_field.dt", "strictly monotone only when dt < epsilon^2/b"]),
    ("set-shape-outside-box", ["--set", "initial.radius=3.5"], ["initial.radius"]),
    ("solver-parametric-bad-table", ["--solver", "parametric", "--set", "parametric.vertices=3"],
     ["parametric.vertices", ">= 8"]),
    ("set-solver-parametric-bad-table", ["--set", "solver=parametric",
                                         "--set", "parametric.dt=0"], ["parametric.dt"]),
    ("solver-unknown", ["--solver", "spectral"], ["--solver", "spectral"]),
    ("t-end-not-a-number", ["--t-end", "abc"], ["--t-end", "abc"]),
    ("t-end-negative", ["--t-end", "-1"], ["t_end", "-1"]),
    ("t-end-zero", ["--t-end", "0"], ["t_end", "0"]),
    ("t-end-nan", ["--t-end", "nan"], ["t_end", "nan"]),
    ("threads-zero", ["--threads", "0"], ["--threads", "must lie in 1..", "got 0"]),
    ("threads-not-a-number", ["--threads", "two"], ["--threads", "'two'"]),
    ("threads-too-many", ["--threads", "100000"], ["--threads", "NUMBA_NUM_THREADS"]),
]


@pytest.mark.parametrize("extra, needles", [c[1:] for c in ARG_CASES],
                         ids=[c[0] for c in ARG_CASES])
def test_bad_run_arguments(tmp_path, capsys, scenario, extra, needles):
    refuse(capsys, ["run", scenario, "--quiet", *extra], *needles)
    assert not (tmp_path / "out").exists()


def test_out_under_a_regular_file(tmp_path, capsys, scenario):
    blocker = tmp_path / "some_file.txt"
    blocker.write_text("not a directory\n")
    target = blocker / "sub"
    refuse(capsys, ["run", scenario, *TINY, "--out", target], "--out", str(target))
    assert blocker.read_text() == "not a directory\n"


def test_out_read_only_directory(tmp_path, capsys, scenario, monkeypatch):
    ro = tmp_path / "read-only"
    ro.mkdir()
    ro.chmod(0o555)
    if os.access(ro, os.W_OK):
        # root (as CI runs) or a file system that ignores the mode: the operating system
        # is asked through these two calls, so let them answer as for a read-only one
        import phasetumour.core.outputs as outputs

        real_access, real_mkdir = os.access, Path.mkdir
        inside = lambda p: Path(p) == ro or ro in Path(p).parents  # noqa: E731

        def access(path, mode, *args, **kwargs):
            return False if inside(path) and mode & os.W_OK else real_access(path, mode)

        def mkdir(self, *args, **kwargs):
            if inside(self) and self != ro:
                raise PermissionError(13, "Permission denied", str(self))
            return real_mkdir(self, *args, **kwargs)

        monkeypatch.setattr(outputs.os, "access", access)
        monkeypatch.setattr(Path, "mkdir", mkdir)
    try:
        refuse(capsys, ["run", scenario, *TINY, "--out", ro], str(ro))
        refuse(capsys, ["run", scenario, *TINY, "--out", ro / "sub"], str(ro / "sub"))
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_out_file_name_taken_by_a_directory(tmp_path, capsys, scenario):
    out = tmp_path / "results"
    (out / f"{NAME}.h5").mkdir(parents=True)
    refuse(capsys, ["run", scenario, *TINY, "--out", out], f"{NAME}.h5")
    assert (out / f"{NAME}.h5").is_dir()


def test_show_non_hdf5_file(capsys, scenario):
    refuse(capsys, ["show", scenario], scenario.name)


def test_show_missing_file(tmp_path, capsys):
    refuse(capsys, ["show", tmp_path / "nothing-here.h5"], "nothing-here.h5")


def test_show_hdf5_file_that_is_not_a_run(tmp_path, capsys):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("data", data=np.arange(3.0))
    refuse(capsys, ["show", path], "other.h5")


def test_show_truncated_run_file(tmp_path, capsys, tiny_run):
    path = tmp_path / "cut.h5"
    path.write_bytes(tiny_run.path.read_bytes()[:3000])
    refuse(capsys, ["show", path], "cut.h5")


def test_show_directory(tmp_path, capsys):
    (tmp_path / "adir").mkdir()
    refuse(capsys, ["show", tmp_path / "adir"], "adir")


def test_list_missing_directory(tmp_path, capsys):
    refuse(capsys, ["list", tmp_path / "no-runs-here"], "no-runs-here")


@pytest.mark.parametrize("argv, needles", [
    (["frobnicate"], ["frobnicate"]),
    ([], ["command"]),
    (["run"], ["file"]),
    (["run", "x.toml", "--no-such-option"], ["--no-such-option"]),
], ids=["unknown-subcommand", "no-subcommand", "run-without-file", "unknown-option"])
def test_bad_command_line(capsys, argv, needles):
    refuse(capsys, argv, *needles)


@pytest.mark.parametrize("argv, needles", [
    (["run", "no-such-scenario.toml"], ["no-such-scenario.toml"]),
    (["run", "radial.toml", "--set", "phase_field.dt=0.06"],
     ["phase_field.dt", "strictly monotone only when dt < epsilon^2/b"]),
    (["frobnicate"], ["frobnicate"]),
    (["show", "radial.toml"], ["radial.toml"]),
], ids=["missing-file", "dt", "unknown-subcommand", "show-not-hdf5"])
def test_real_process_exit_status_and_one_line(tmp_path, scenario, argv, needles):
    proc = subprocess.run([sys.executable, "-m", "phasetumour", *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    assert_one_error_line(proc.stderr, *needles)
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------- nothing already written is lost

PRECIOUS = b"\x89HDF\r\n\x1a\n" + bytes(range(256)) + b"results of a week-long run"


@pytest.fixture
def precious(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    path = out / f"{NAME}.h5"
    path.write_bytes(PRECIOUS)
    return path


@pytest.mark.parametrize("extra, needles", [
    (["--set", "model.alpha=-1"], ["model.alpha"]),
    (["--set", "phase_field.h_fine=oops"], ["phase_field.h_fine", "oops"]),
    (["--set", "phase_field.dt=0.5"], ["phase_field.dt", "strictly monotone"]),
    (["--set", "phase_field.colour=1"], ["phase_field.colour"]),
    (["--set", "nonsense"], ["nonsense"]),
    (["--solver", "parametric", "--set", "parametric.h_bulk=-1"], ["parametric.h_bulk"]),
    (["--t-end", "-1"], ["t_end"]),
], ids=["bad-value", "bad-type", "bad-dt", "unknown-key", "malformed-set", "parametric",
        "bad-t-end"])
def test_refused_run_keeps_existing_file(capsys, scenario, precious, extra, needles):
    refuse(capsys, ["run", scenario, *TINY, *extra, "--out", precious.parent], *needles)
    assert precious.read_bytes() == PRECIOUS
    assert list(precious.parent.iterdir()) == [precious]


def test_shape_just_outside_the_usable_box(capsys, scenario, precious):
    # box - pi*epsilon/2 = 3 - 0.2356 = 2.764 > 2.75, but 2.75 + 0.2356 > 3 - 0.05/2
    refuse(capsys, ["run", scenario, *TINY, "--set", "initial.radius=2.75",
                    "--out", precious.parent], "initial.radius")
    assert precious.read_bytes() == PRECIOUS


# ---------------------------------------------------------------------- a real tiny run


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """Run the tiny scenario once for the module through ``main``."""
    base = tmp_path_factory.mktemp("tiny")
    source = base / "radial.toml"
    shutil.copyfile(SOURCE, source)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", str(source), *TINY, "--out", str(base / "tmp")])
    return SimpleNamespace(rc=rc, stdout=out.getvalue(), stderr=err.getvalue(),
                           path=base / "tmp" / f"{NAME}.h5")


def test_tiny_run_succeeds(tiny_run):
    assert tiny_run.rc == 0, tiny_run.stderr
    assert tiny_run.stderr == ""  # --quiet: no progress bar
    assert tiny_run.path.is_file()
    assert h5py.is_hdf5(tiny_run.path)
    assert str(tiny_run.path) in tiny_run.stdout
    match = re.search(r"after (\d+) steps", tiny_run.stdout)
    assert match and int(match.group(1)) == STEPS


def test_tiny_run_root_attributes(tiny_run):
    with h5py.File(tiny_run.path, "r") as f:
        attrs = dict(f.attrs)
    assert attrs["solver"] == "phase-field"
    assert attrs["version"] == phasetumour.__version__
    assert attrs["ended"] == "done"
    doc = tomllib.loads(attrs["scenario"])
    assert doc["name"] == NAME
    assert doc["phase_field"]["h_fine"] == 0.05
    assert doc["phase_field"]["epsilon"] == 0.15
    assert doc["phase_field"]["h_interior"] == 0.1
    assert doc["phase_field"]["h_coarse"] == 0.4
    assert doc["phase_field"]["dt"] == DT
    assert doc["output"]["t_end"] == T_END
    assert doc["output"]["snapshot_every"] == EVERY
    # untouched values come from the file
    original = tomllib.loads(SOURCE.read_text(encoding="utf-8"))
    assert doc["model"] == original["model"]
    assert doc["initial"] == original["initial"]


def test_tiny_run_history(tiny_run):
    with h5py.File(tiny_run.path, "r") as f:
        hist = f["history"]
        for key in ("t", "area", "perimeter", "radius"):
            assert key in hist, key
            assert hist[key].ndim == 1
            assert hist[key].dtype.kind == "f"
        t, area, perimeter, radius = (hist[k][()] for k in ("t", "area", "perimeter", "radius"))
    assert t.shape == area.shape == perimeter.shape == radius.shape == (STEPS + 1,)
    assert t[0] == 0.0
    assert np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(T_END, abs=1e-12)
    np.testing.assert_allclose(radius, np.sqrt(area / np.pi), rtol=1e-12)
    assert np.all(np.isfinite(perimeter)) and np.all(perimeter > 0)
    # a circle of radius 1.5 with Q = R0 grows
    assert radius[0] == pytest.approx(1.5, abs=0.05)
    assert radius[-1] > radius[0]


def test_tiny_run_snapshots(tiny_run):
    with h5py.File(tiny_run.path, "r") as f:
        names = sorted(f["snapshots"])
        assert names == [f"{i:06d}" for i in range(len(names))]
        times = [float(f["snapshots"][n].attrs["t"]) for n in names]
        groups = [{k: f["snapshots"][n][k][()] for k in ("x", "y", "h", "phi", "u")}
                  for n in names]
    assert times[0] == 0.0  # the initial state
    np.testing.assert_allclose(times, [0.0, 0.01, 0.02], atol=1e-12)
    area = (2 * BOX) ** 2
    for t, g in zip(times, groups):
        n = g["x"].shape
        for key, value in g.items():
            assert value.ndim == 1, key
            assert value.shape == n, key
            assert np.all(np.isfinite(value)), key
        assert np.all(np.abs(g["phi"]) <= 1.0), t
        assert np.sum(g["h"] ** 2) == pytest.approx(area, rel=1e-12), t
        outside = g["phi"] == -1.0
        assert outside.any() and (g["phi"] == 1.0).any()
        assert np.all(g["u"][outside] == 0.0), t
        assert np.all(np.abs(g["x"]) < BOX) and np.all(np.abs(g["y"]) < BOX)


def test_show_tiny_run(capsys, tiny_run):
    rc = main(["show", str(tiny_run.path)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert err == ""
    assert NAME in out
    assert re.search(r"snapshots:\s*3\b", out), out


# ------------------------------------------------------------------------------- Ctrl-C


def _tiny_argv(scenario, out):
    return ["run", str(scenario), *TINY, "--out", str(out)]


def test_ctrl_c_writes_a_valid_file_and_exits_130(tmp_path, capsys, monkeypatch, scenario):
    from phasetumour.diffuse.stepper import PhaseFieldStepper

    original = PhaseFieldStepper.step
    calls = []

    def step(self, state):
        calls.append(state.step)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return original(self, state)

    monkeypatch.setattr(PhaseFieldStepper, "step", step)
    rc = main(_tiny_argv(scenario, tmp_path / "tmp"))
    out, err = capsys.readouterr()
    assert rc == 130, err
    assert len(calls) == 3
    assert "Traceback" not in err
    path = tmp_path / "tmp" / f"{NAME}.h5"
    assert h5py.is_hdf5(path)
    with h5py.File(path, "r") as f:
        assert f.attrs["ended"] == "interrupted"
        t = f["history"]["t"][()]
        for key in ("area", "perimeter", "radius"):
            assert f["history"][key].shape == t.shape
        names = sorted(f["snapshots"])
        last = f["snapshots"][names[-1]]
        last_t = float(last.attrs["t"])
        assert float(f["snapshots"][names[0]].attrs["t"]) == 0.0
        assert last["phi"].shape == last["u"].shape == last["x"].shape
    assert t.shape == (3,)  # the initial state and the two completed steps
    np.testing.assert_allclose(t, [0.0, DT, 2 * DT], atol=1e-12)
    assert last_t == t[-1]
    assert "interrupted" in out
    # show still reads it
    assert main(["show", str(path)]) == 0
    assert "interrupted" in capsys.readouterr().out


def test_ctrl_c_during_the_pressure_solve_keeps_file_consistent(tmp_path, capsys,
                                                                 monkeypatch, scenario):
    from phasetumour.diffuse.pressure import PressureSolver

    original = PressureSolver.solve
    calls = []

    def solve(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:  # the initial solve, step 1, then inside step 2
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(PressureSolver, "solve", solve)
    rc = main(_tiny_argv(scenario, tmp_path / "tmp"))
    capsys.readouterr()
    assert rc == 130
    with h5py.File(tmp_path / "tmp" / f"{NAME}.h5", "r") as f:
        assert f.attrs["ended"] == "interrupted"
        t = f["history"]["t"][()]
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert float(last.attrs["t"]) == t[-1]


# --------------------------------------------------------------------------------- list


def _expected_listing():
    rows = []
    for path in sorted(RUNS.glob("*.toml")):
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
        rows.append((path.name, doc["description"]))
    assert rows, "no scenarios in runs/"
    return rows


@pytest.mark.parametrize("argv", [["list", str(RUNS)], ["list"]], ids=["explicit", "default"])
def test_list_runs(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert err == ""
    assert "INVALID" not in out
    lines = out.splitlines()
    for name, description in _expected_listing():
        assert any(name in line and description in line for line in lines), \
            f"{name} with its description not listed:\n{out}"
    assert len(lines) == len(_expected_listing())


def test_a_crash_inside_a_run_is_recorded_in_the_file(tmp_path, monkeypatch):
    """A bug (not a solver stop) propagates, but the file is closed and says so."""
    from phasetumour.diffuse.stepper import PhaseFieldStepper

    def broken(self, state):
        raise IndexError("index 0 is out of bounds")

    monkeypatch.setattr(PhaseFieldStepper, "step", broken)
    with pytest.raises(IndexError):
        main(["run", str(SOURCE), "--out", str(tmp_path), *TINY])
    with h5py.File(tmp_path / f"{NAME}.h5", "r") as f:
        assert f.attrs["ended"] == "crashed: IndexError: index 0 is out of bounds"
        assert f["history/t"].shape == (1,)


def test_shipped_scenarios_are_the_package_data(tmp_path):
    """The package reaches runs/ as its data directory (what ``pip install .`` copies;
    .ci/run checks the non-editable install itself)."""
    from importlib.resources import files

    from phasetumour.core.paths import SHIPPED_RUNS

    data = files("phasetumour") / "runs"
    assert sorted(p.name for p in data.iterdir() if p.name.endswith(".toml")) == \
        sorted(p.name for p in RUNS.glob("*.toml"))
    assert SHIPPED_RUNS.samefile(RUNS)


@pytest.mark.parametrize("given", [NAME, f"{NAME}.toml"])
def test_run_a_shipped_scenario_by_name_from_anywhere(tmp_path, capsys, given):
    """From a directory with no runs/ in it (the fixture's empty one)."""
    rc = main(["run", given, "--out", str(tmp_path), *TINY])
    out, err = capsys.readouterr()
    assert rc == 0, err
    with h5py.File(tmp_path / f"{NAME}.h5", "r") as f:
        assert f["history/t"].shape == (STEPS + 1,)
        assert tomllib.loads(f.attrs["scenario"])["name"] == NAME


def test_a_missing_name_is_still_a_missing_file(tmp_path, capsys):
    rc = main(["run", "no-such-scenario", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "no-such-scenario" in err
    assert not any(tmp_path.iterdir())


def test_threads_fixes_the_count(tmp_path, scenario, monkeypatch):
    import numba

    from phasetumour.core import parallel

    monkeypatch.setattr(parallel, "fixed", None)
    with parallel.threads(numba.config.NUMBA_NUM_THREADS):
        assert main(["run", str(scenario), "--quiet", "--threads", "1", "--t-end", "0.02",
                     "--out", str(tmp_path / "o")]) == 0
        assert parallel.fixed == 1 and numba.get_num_threads() == 1
        # a later command of the same process without --threads is tuned again
        assert main(["list"]) == 0
        assert parallel.fixed is None
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS


@pytest.mark.parametrize("value", ["0", "-3", "two"])
def test_a_bad_numba_thread_count_is_one_line(capsys, monkeypatch, value):
    monkeypatch.setenv("NUMBA_NUM_THREADS", value)
    refuse(capsys, ["list"], "NUMBA_NUM_THREADS", repr(value))
