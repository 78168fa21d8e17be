"""Resume (issue 15, items 1 and 2): a run stopped and continued is the run made in one go,
to the bit, for both solvers; a run killed at any moment leaves a file that ``show``,
``plot`` and ``--resume`` read up to its last whole snapshot; a file that cannot be resumed
is refused in one line, with exit status 2, and left as it was.
"""

import hashlib
import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

from phasetumour.commands.cli import main
from phasetumour.core.runfile import complete_snapshots, read_run

# the merging demo, coarse: adaptive steps, a regrid before t = 0.3, beta = 0
MERGING = ["merging", "--quiet", "--set", "output.snapshot_every=0.1",
           "--set", "phase_field.h_fine=0.04", "--set", "phase_field.epsilon=0.12"]
# beta > 0 (the curvature extension) with fixed steps
RADIAL = ["radial-a1-b0.1", "--quiet", "--set", "output.snapshot_every=0.01",
          "--set", "phase_field.h_fine=0.05", "--set", "phase_field.epsilon=0.15",
          "--set", "phase_field.h_interior=0.1", "--set", "phase_field.h_coarse=0.4",
          "--set", "phase_field.dt=0.002"]
PARAMETRIC = ["radial-a1-b0.1", "--quiet", "--solver", "parametric",
              "--set", "output.snapshot_every=0.02"]


def _run(argv, capsys=None):
    status = main(argv)
    if capsys is not None:
        capsys.readouterr()
    assert status == 0
    return status


def assert_identical(one, two):
    """Every history column and every snapshot dataset equal, NaN where NaN."""
    with h5py.File(one, "r") as a, h5py.File(two, "r") as b:
        assert sorted(a["history"]) == sorted(b["history"])
        for key in a["history"]:
            assert np.array_equal(a["history"][key][()], b["history"][key][()],
                                  equal_nan=True), key
        assert sorted(a["snapshots"]) == sorted(b["snapshots"])
        for name in a["snapshots"]:
            ga, gb = a["snapshots"][name], b["snapshots"][name]
            assert ga.attrs["t"] == gb.attrs["t"] and ga.attrs["step"] == gb.attrs["step"]
            for key, value in ga.items():
                if isinstance(value, h5py.Dataset):
                    assert np.array_equal(value[()], gb[key][()]), (name, key)
        assert a.attrs["scenario"] == b.attrs["scenario"]
        assert b.attrs["ended"] == "done"


@pytest.mark.parametrize("argv, t_half, t_end", [(MERGING, 0.2, 0.4), (RADIAL, 0.02, 0.04),
                                                 (PARAMETRIC, 0.04, 0.08)],
                         ids=["phase-field-adaptive", "phase-field-beta", "parametric"])
def test_stopped_and_resumed_is_the_run_in_one_go(tmp_path, capsys, argv, t_half, t_end):
    _run(["run", *argv, "--t-end", str(t_end), "--out", str(tmp_path / "one")], capsys)
    _run(["run", *argv, "--t-end", str(t_half), "--out", str(tmp_path / "two")], capsys)
    two = tmp_path / "two" / f"{argv[0]}.h5"
    _run(["run", "--resume", str(two), "--t-end", str(t_end), "--quiet"], capsys)
    assert_identical(tmp_path / "one" / f"{argv[0]}.h5", two)
    with h5py.File(two, "r") as f:  # the merging run has regridded by then
        cells = f["history/cells"][()] if "cells" in f["history"] else np.zeros(2)
    if argv is MERGING:
        assert np.unique(cells).size > 1


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished")
    assert main(["run", *RADIAL, "--t-end", "0.02", "--out", str(out)]) == 0
    return out / "radial-a1-b0.1.h5"


def _refused(capsys, path, argv, needle):
    before = _digest(path)
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and needle in err, err
    assert _digest(path) == before


def test_a_finished_run_needs_a_later_t_end(tmp_path, capsys, finished):
    _refused(capsys, finished, ["run", "--resume", str(finished)], "give a later --t-end")


@pytest.mark.parametrize("extra, needle", [
    (["radial-a1-b0.1"], "FILE cannot be given"),
    (["--set", "model.Q=2"], "--set cannot be given"),
    (["--solver", "parametric"], "--solver cannot be given"),
    (["--out", "elsewhere"], "--out cannot be given")])
def test_resume_takes_the_settings_of_its_file(capsys, finished, extra, needle):
    _refused(capsys, finished, ["run", "--resume", str(finished), "--t-end", "0.04", *extra],
             needle)


def _copy(finished, tmp_path, edit):
    path = tmp_path / "copy.h5"
    path.write_bytes(finished.read_bytes())
    edit(path)
    return path


def _set_version(path):
    with h5py.File(path, "a") as f:
        f.attrs["version"] = "0.0.1"


def _drop_checkpoints(path):
    with h5py.File(path, "a") as f:
        for g in f["snapshots"].values():
            g.pop("resume", None)


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 3])


@pytest.mark.parametrize("edit, needle", [
    (_set_version, "written by phasetumour 0.0.1"),
    (_drop_checkpoints, "no whole snapshot with a checkpoint"),
    (_truncate, "cannot resume")], ids=["version", "no-checkpoint", "truncated"])
def test_a_file_that_cannot_be_resumed_is_refused(tmp_path, capsys, finished, edit, needle):
    path = _copy(finished, tmp_path, edit)
    _refused(capsys, path, ["run", "--resume", str(path), "--t-end", "0.04"], needle)


def test_other_settings_are_refused(tmp_path, capsys, finished):
    """A checkpoint whose grid is not the scenario's (the box edited in the file)."""
    def edit(path):
        with h5py.File(path, "a") as f:
            f.attrs["scenario"] = str(f.attrs["scenario"]).replace("box = 3.0", "box = 3.5")
    path = _copy(finished, tmp_path, edit)
    _refused(capsys, path, ["run", "--resume", str(path), "--t-end", "0.04"],
             "does not fit its scenario")


WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from phasetumour.core.runfile import RunWriter
    writer = RunWriter(sys.argv[1], 'name = "killed"', "phase-field", flush_seconds=0.01)
    rng = np.random.default_rng(0)
    print("ready", flush=True)
    for k in range(10**6):
        writer.append_history({"t": float(k), "area": 1.0})
        if k % 5 == 0:
            cells = rng.random(120_000)
            print(k // 5, flush=True)  # the snapshots before this one are whole
            writer.write_snapshot(float(k), {"x": cells, "phi": cells}, step=k,
                                  resume=({"warm": cells}, {"control_dt": 0.1}))
""")


def test_a_writer_killed_at_random_moments_leaves_whole_snapshots(tmp_path):
    """SIGKILL at 10 random moments of a writer that spends most of its time writing
    snapshots (large, compressed), from before the first to inside the sixth: every file
    opens, each snapshot the writer had finished is whole and reads back exactly as
    written, with the history up to it, and the last has the checkpoint to resume from."""
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    rng = random.Random(15)
    for trial in range(10):
        path = tmp_path / f"killed{trial}.h5"
        child = subprocess.Popen([sys.executable, str(script), str(path)],
                                 stdout=subprocess.PIPE, text=True)
        assert child.stdout.readline() == "ready\n"
        finished = rng.randrange(6)
        if trial:  # the first is killed before any snapshot
            while int(child.stdout.readline()) < finished:
                pass
        time.sleep(rng.uniform(0.0, 0.03))
        child.send_signal(signal.SIGKILL)
        child.wait()
        with h5py.File(path, "r") as f:
            whole = complete_snapshots(f)
            assert len(whole) >= (finished if trial else 0)
            if whole:  # the last whole snapshot keeps its checkpoint
                assert "resume" in whole[-1]
            expected = np.random.default_rng(0)
            for g in whole:
                cells = expected.random(120_000)
                assert np.array_equal(g["phi"][()], cells)
                if g is whole[-1]:  # older ones are dropped (their space reused)
                    assert np.array_equal(g["resume/warm"][()], cells)
                assert f["history/t"].shape[0] >= g.attrs["step"] + 1


def test_a_killed_run_resumes_to_the_run_in_one_go(tmp_path, capsys):
    """A real run killed (SIGKILL) part-way, then ``show``, ``read_run`` (what ``plot``
    reads) and ``--resume``: the same file as a run never stopped."""
    argv = [*MERGING, "--t-end", "1.0"]
    _run(["run", *argv, "--out", str(tmp_path / "one")], capsys)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    path = tmp_path / "two" / "merging.h5"
    child = subprocess.Popen([sys.executable, "-m", "phasetumour", "run", *argv,
                              "--out", str(tmp_path / "two")], env=env, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until a few snapshots are in
        time.sleep(0.05)
        try:
            with h5py.File(path, "r", locking=False) as f:
                if len(complete_snapshots(f)) >= 4:
                    break
        # read while the child writes: h5py may also give None for a group being written
        except (OSError, KeyError, RuntimeError, AttributeError):
            pass
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert main(["show", str(path)]) == 0
    shown = capsys.readouterr().out
    run = read_run(path)
    assert 4 <= len(run.snapshots) <= 10 and "snapshots:" in shown
    _run(["run", "--resume", str(path), "--quiet"], capsys)
    assert_identical(tmp_path / "one" / "merging.h5", path)
