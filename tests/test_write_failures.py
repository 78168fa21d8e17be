"""Output that cannot be written (issue 15): an output directory that cannot be used is
refused naming ``--out`` (exit 2) and touches nothing; a disk that fills during a run
stops it cleanly (exit 1, one line, no traceback) and its file keeps the snapshots and
the history written before, readable by ``show``.

The full disk is simulated two ways: the free space the writer asks for before each
write falls to nothing (what a real full disk meets first: on a 3 MB tmpfs the run
stopped so, with 21 snapshots kept, where before HDF5 had crashed the process with a
segmentation fault), or HDF5 raises ``OSError(ENOSPC)`` in the middle of a snapshot, a
history flush or a file flush.
"""

import errno
from pathlib import Path

import h5py
import pytest

import phasetumour.core.runfile as runfile
from phasetumour.commands.cli import main
from phasetumour.core.runfile import complete_snapshots
from phasetumour.commands.paper import finished
from phasetumour.scenario import load_scenario

RUNS = Path(__file__).resolve().parent.parent / "runs"
SOURCE = RUNS / "radial-a1-b0.1.toml"
NAME = "radial-a1-b0.1"
# ten steps of 0.002, a snapshot every other: t = 0, 0.004, ..., 0.02
TINY = ["--t-end", "0.02", "--set", "output.snapshot_every=0.004",
        "--set", "phase_field.h_fine=0.05", "--set", "phase_field.epsilon=0.15",
        "--set", "phase_field.h_interior=0.1", "--set", "phase_field.h_coarse=0.4",
        "--set", "phase_field.dt=0.002", "--quiet"]
PRECIOUS = b"\x89HDF\r\n\x1a\n" + b"the only copy of last week's run"


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def run(capsys, out):
    status = main(["run", str(SOURCE), *TINY, "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    return status, stdout, stderr


def one_error_line(stderr, *needles):
    assert "Traceback" not in stderr and "Exception ignored" not in stderr, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1 and stderr.endswith("\n"), stderr
    assert lines[0].startswith("phasetumour: error: "), stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def stored(path):
    """``(snapshot times, history length of every column, ended)`` of a run file; every
    snapshot is whole (marked complete, with all its arrays)."""
    with h5py.File(path, "r") as f:
        groups = complete_snapshots(f)
        assert len(f["snapshots"]) == len(groups)
        for group in groups:
            assert {"x", "y", "h", "phi", "u", "kappa"} <= set(group)
        lengths = {f["history"][key].shape[0] for key in f["history"]}
        return ([float(g.attrs["t"]) for g in groups], lengths,
                str(f.attrs.get("ended", "")))


def check_stopped(capsys, status, stderr, path, snapshots):
    """Exit 1, one line naming the file and the time, and a file that ``show`` reads
    with ``snapshots`` snapshots, history columns of one length, and why it ended."""
    assert status == 1, stderr
    one_error_line(stderr, str(path), "the run stopped at t = ",
                   "the file keeps what was written before")
    times, lengths, ended = stored(path)
    assert len(times) == snapshots
    assert len(lengths) == 1
    assert ended.startswith("write failed: cannot write")
    assert main(["show", str(path)]) == 0
    assert f"snapshots: {snapshots} at" in capsys.readouterr().out


# -------------------------------------------------------------------- the disk fills up

def disk_fills_after(monkeypatch, snapshots):
    """The disk reports no free space once ``snapshots`` snapshots are written."""
    written = []
    real_write = runfile.RunWriter.write_snapshot

    def write_snapshot(self, t, arrays, **kwargs):
        index = real_write(self, t, arrays, **kwargs)
        written.append(index)
        return index

    monkeypatch.setattr(runfile.RunWriter, "write_snapshot", write_snapshot)
    monkeypatch.setattr(runfile, "_free_bytes",
                        lambda path: 0 if len(written) >= snapshots else 10**12)


def test_a_full_disk_stops_the_run_and_keeps_what_was_written(tmp_path, capsys,
                                                              monkeypatch):
    disk_fills_after(monkeypatch, 3)
    status, stdout, stderr = run(capsys, tmp_path / "out")
    path = tmp_path / "out" / f"{NAME}.h5"
    check_stopped(capsys, status, stderr, path, 3)
    assert "no space left on its disk" in stderr
    assert stored(path)[0] == pytest.approx([0.0, 0.004, 0.008])
    assert "write failed" in stdout


def test_a_disk_full_before_the_start_leaves_an_existing_file_alone(tmp_path, capsys,
                                                                    monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / f"{NAME}.h5").write_bytes(PRECIOUS)
    monkeypatch.setattr(runfile, "_free_bytes", lambda path: 1000)
    status, stdout, stderr = run(capsys, out)
    assert status == 2 and stdout == ""
    one_error_line(stderr, "no space left", "--out")
    assert (out / f"{NAME}.h5").read_bytes() == PRECIOUS


def test_a_full_disk_at_the_last_snapshot_is_not_a_finished_run(tmp_path, capsys,
                                                                  monkeypatch):
    # snapshots at 0, 0.006, 0.012, 0.018 in the loop, which reaches t_end; then the
    # final one (t = 0.02) cannot be written
    disk_fills_after(monkeypatch, 4)
    every = ["--set", "output.snapshot_every=0.006"]
    status = main(["run", str(SOURCE), *TINY, *every, "--out", str(tmp_path / "out")])
    stdout, stderr = capsys.readouterr()
    path = tmp_path / "out" / f"{NAME}.h5"
    check_stopped(capsys, status, stderr, path, 4)
    # so the gallery runs it again instead of reusing it
    overrides = [*TINY[3:-1:2], every[1]]
    assert finished(path, load_scenario(SOURCE, overrides=overrides, t_end=0.02)) is None


def enospc_after(monkeypatch, cls, name, calls, where=lambda self, *a, **k: True,
                 once=False):
    """``cls.name`` raises ``OSError(ENOSPC)`` from its ``calls``-th call on (only at
    that call if ``once``) of the calls ``where`` selects, as HDF5 on a full disk."""
    real = getattr(cls, name)
    count = []

    def failing(self, *args, **kwargs):
        if where(self, *args, **kwargs):
            count.append(1)
            if len(count) == calls or (len(count) > calls and not once):
                raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(cls, name, failing)


def test_hdf5_failing_inside_a_snapshot_leaves_no_snapshot_in_part(tmp_path, capsys,
                                                                   monkeypatch):
    # the pressure of the third snapshot, after its phi
    enospc_after(monkeypatch, h5py.Group, "create_dataset", 1,
                 where=lambda self, name, *a, **k: (self.name, name) == ("/snapshots/000002",
                                                                         "u"))
    status, stdout, stderr = run(capsys, tmp_path / "out")
    path = tmp_path / "out" / f"{NAME}.h5"
    check_stopped(capsys, status, stderr, path, 2)
    assert "No space left on device" in stderr


def test_hdf5_failing_to_flush_stops_the_run(tmp_path, capsys, monkeypatch):
    # the flush of the third snapshot, before it is marked whole
    enospc_after(monkeypatch, h5py.File, "flush", 1,
                 where=lambda self: len(self["snapshots"]) == 3)
    status, stdout, stderr = run(capsys, tmp_path / "out")
    check_stopped(capsys, status, stderr, tmp_path / "out" / f"{NAME}.h5", 2)


def test_history_failing_to_grow_keeps_its_columns_of_one_length(tmp_path, capsys,
                                                                 monkeypatch):
    # the history is written at every flush: fail half-way through its columns (once:
    # shrinking them back needs no space)
    enospc_after(monkeypatch, h5py.Dataset, "resize", 20, once=True,
                 where=lambda self, *a, **k: self.name.startswith("/history/"))
    status, stdout, stderr = run(capsys, tmp_path / "out")
    path = tmp_path / "out" / f"{NAME}.h5"
    assert status == 1, stderr
    times, lengths, ended = stored(path)
    assert len(lengths) == 1 and ended.startswith("write failed")
    assert main(["show", str(path)]) == 0


# ------------------------------------------------------ an output directory that cannot be


def test_out_is_a_file(tmp_path, capsys):
    (tmp_path / "out").write_bytes(PRECIOUS)
    status, stdout, stderr = run(capsys, tmp_path / "out")
    assert status == 2
    one_error_line(stderr, "--out", str(tmp_path / "out"))
    assert (tmp_path / "out").read_bytes() == PRECIOUS


def test_out_file_that_cannot_be_opened_names_out(tmp_path, capsys):
    # the run file's name is taken by a directory
    (tmp_path / "out" / f"{NAME}.h5").mkdir(parents=True)
    status, stdout, stderr = run(capsys, tmp_path / "out")
    assert status == 2
    one_error_line(stderr, "--out", f"{NAME}.h5")
    assert (tmp_path / "out" / f"{NAME}.h5").is_dir()
