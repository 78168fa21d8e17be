"""HDF5 run files: the layout every solver writes and every reader relies on.

Root attributes ``scenario`` (the TOML text as run), ``solver``, ``version``, and at the
end ``ended`` (why the run stopped) and ``wall_seconds``, with ``last_good_snapshot`` and
``last_good_t`` when a solver stopped the run (that snapshot has ``last_good = True``); group
``history`` of 1-D float datasets extended every step; groups ``snapshots/000000``, ...
each with attribute ``t``, 1-D datasets of cell (or vertex) values and the datasets of
the solver's meshes; beside it ``NAME.xdmf`` (:mod:`.xdmf`) when the solver has meshes.
"""

import contextlib
import os
import shutil
import time
from dataclasses import dataclass, field

import h5py
import numpy as np

from .. import __version__
from .errors import OutputError, UserError
from .xdmf import XdmfWriter

#: Version of the layout: 2 marks whole snapshots ``complete`` and may hold checkpoints.
FORMAT = 2

#: Bytes kept free on the disk of a run file, beyond the raw size of what is written
#: next: HDF5 that meets a full disk part way through a write left itself unable to
#: flush (a segmentation fault, on a full tmpfs), so the writer stops before.
RESERVE = 1 << 20

#: What a failed write of HDF5 (or of the XDMF beside it) raises.
_WRITE_ERRORS = (OSError, RuntimeError)


def _locked(exc):
    # HDF5's own words; "lock" alone is in "bad superblock", which a damaged file gives
    return isinstance(exc, OSError) and "unable to lock file" in str(exc)


def unreadable(exc):
    """Why a run file could not be read, for a one-line message: a file that another
    process is writing is locked by HDF5."""
    return "in use by another process" if _locked(exc) else str(exc)


def _refuse_if_in_use(path):
    """Raise :class:`UserError` if another process holds ``path`` open (HDF5's file lock).

    ``h5py.File(path, "w")`` truncates the file before it meets the lock, so a run being
    written would be destroyed: test the lock first by opening without truncating.
    """
    try:
        h5py.File(path, "a").close()
    except FileNotFoundError:
        pass
    except OSError as exc:  # a file that is not HDF5 may be overwritten
        if _locked(exc):
            raise UserError(f"{path}: in use by another process (a run is writing it); "
                            "choose another --out") from None


class RunWriter:
    """Write one run file, flushing the history at most every ``flush_seconds``, and
    the XDMF of its ``meshes`` (:mod:`.xdmf`; none without meshes).

    A write that fails (a full disk: less than :data:`RESERVE` bytes free beyond what
    is written next, or an ``OSError`` of HDF5) raises :class:`OutputError` and leaves
    the file as the last flush wrote it: a snapshot written in part is removed, history
    columns keep their common length. The writer then writes nothing more, and
    :meth:`close` records ``ended = "write failed: ..."`` if it can; ``error`` holds
    the message.
    """

    def __init__(self, path, scenario_text, solver, flush_seconds=1.0, meshes=()):
        self.path = str(path)
        self.error = None
        _refuse_if_in_use(self.path)
        # before "w" truncates what may be a finished run file
        free = _free_bytes(self.path)
        if free < RESERVE:
            raise UserError(f"{self.path}: no space left on its disk ({free} bytes free); "
                            "choose another --out")
        self.file = h5py.File(self.path, "w")
        try:
            self.file.attrs["scenario"] = scenario_text
            self.file.attrs["solver"] = solver
            self.file.attrs["version"] = __version__
            self.file.attrs["format"] = FORMAT
            self.history = self.file.create_group("history")
            self.snapshots = self.file.create_group("snapshots")
            self.flush_seconds = flush_seconds
            self._rows = []
            self._checkpointed = []  # the snapshots that hold a checkpoint
            # the skeleton on disk at once: a process killed before the first flush would
            # leave a superblock pointing at object headers never written
            self.file.flush()
            self._last_flush = self._opened = time.monotonic()
            self._start_xdmf(meshes)
        except BaseException:
            self.file.close()
            raise

    def _start_xdmf(self, meshes):
        """The XDMF of the whole snapshots in the file so far, written at once: a
        previous run's XDMF may name snapshots that the file no longer has."""
        self.meshes = tuple(meshes)
        self._last_mesh = {}
        self.xdmf = XdmfWriter(self.path, self.meshes) if self.meshes else None
        if self.xdmf is not None:
            for group in complete_snapshots(self.file):
                _add_meshes(group, self.meshes)
                self.xdmf.add(group)
            self.xdmf.write()

    @classmethod
    def reopen(cls, path, snapshots, rows, scenario_text, flush_seconds=1.0, meshes=()):
        """Continue writing the run file ``path`` after its first ``snapshots`` snapshots
        and ``rows`` history rows (what :mod:`phasetumour.core.resume` resumes from):
        anything written after them, and the marks of how the run ended, are removed;
        the wall time goes on from the file's."""
        _refuse_if_in_use(str(path))
        self = cls.__new__(cls)
        self.path = str(path)
        self.error = None
        self.file = h5py.File(self.path, "a")
        self.history, self.snapshots = self.file["history"], self.file["snapshots"]
        for name in sorted(self.snapshots)[snapshots:]:
            del self.snapshots[name]
        for column in self.history.values():
            column.resize((min(rows, column.shape[0]),))
        for key in ("ended", "last_good_snapshot", "last_good_t"):
            self.file.attrs.pop(key, None)
        self.file.attrs["scenario"] = scenario_text
        self.flush_seconds = flush_seconds
        self._rows = []
        # a kill between two checkpoints' writes can leave more than one
        self._checkpointed = [name for name, g in self.snapshots.items() if "resume" in g]
        self._last_flush = time.monotonic()
        self._opened = self._last_flush - float(self.file.attrs.pop("wall_seconds", 0.0))
        self.file.flush()
        self._start_xdmf(meshes)
        return self

    def _fail(self, why):
        """Record the first failure and return the :class:`OutputError` to raise."""
        if self.error is None:
            self.error = f"cannot write {self.path}: {why}"
        return OutputError(self.error)

    def _reserve(self, nbytes):
        free = _free_bytes(self.path)
        if free < nbytes + RESERVE:
            raise self._fail(f"no space left on its disk ({free} bytes free, the next "
                             f"write needs about {nbytes + RESERVE})")

    def append_history(self, row):
        """Add one row (a mapping of names to floats). Rows are buffered and written in
        blocks at every flush: one HDF5 write per dataset per step cost 4 ms."""
        self._rows.append(row)
        if time.monotonic() - self._last_flush > self.flush_seconds:
            self.flush()

    def _write_rows(self):
        if not self._rows:
            return
        self._reserve(8 * len(self._rows) * len(self._rows[0]))
        lengths = {}
        try:
            for key in self._rows[0]:
                if key not in self.history:
                    self.history.create_dataset(key, shape=(0,), maxshape=(None,),
                                                dtype="f8", chunks=(1024,))
                ds = self.history[key]
                start = lengths[key] = ds.shape[0]
                ds.resize((start + len(self._rows),))
                ds[start:] = [row[key] for row in self._rows]
        except _WRITE_ERRORS as exc:
            for key, start in lengths.items():  # every column as long as before
                with _quietly():
                    self.history[key].resize((start,))
            raise self._fail(_why(exc)) from None
        self._rows = []

    def write_snapshot(self, t, arrays, step=None, resume=None):
        """Store the arrays of one snapshot at time ``t`` after ``step`` steps, with
        ``resume`` = (arrays, attributes) of the solver's checkpoint in its group
        ``resume`` (which then leaves the earlier snapshots), and the datasets of the
        meshes; returns its index.

        The attribute ``complete`` is set last, after everything else reached the file:
        a run killed while writing leaves a snapshot without it, which readers skip. The
        XDMF lists the snapshot only then.
        """
        if self.error is not None:
            raise OutputError(self.error)
        arrays = {key: np.asarray(value) for key, value in arrays.items()}
        # the arrays, their checkpoint and meshes (bounded by a few times the arrays)
        self._reserve(4 * sum(a.nbytes for a in arrays.values()))
        index = len(self.snapshots)
        name = f"{index:06d}"
        try:
            group = self.snapshots.create_group(name)
            group.attrs["t"] = float(t)
            if step is not None:
                group.attrs["step"] = int(step)
            _store(group, arrays)
            for mesh in self.meshes:
                self._store_mesh(group, mesh, arrays)
            if resume is not None:
                resume_arrays, resume_attrs = resume
                sub = _store(group.create_group("resume"), resume_arrays)
                for key, value in resume_attrs.items():
                    sub.attrs[key] = value
            self.flush()
        except _WRITE_ERRORS as exc:  # an OutputError of the flush among them
            with _quietly():  # no snapshot in part
                del self.snapshots[name]
            raise self._fail(_why(exc)) from None
        try:
            group.attrs["complete"] = True
            self.file.flush()
            if resume is not None:
                # one checkpoint is enough to continue from, and the file half the size;
                # the older one goes only now that the new one is whole on disk, and HDF5
                # reuses its space for the next
                for old in self._checkpointed:
                    del self.snapshots[old]["resume"]
                self._checkpointed = [name]
            if self.xdmf is not None:
                self.xdmf.add(group)
                self.xdmf.write()
        except _WRITE_ERRORS as exc:
            raise self._fail(_why(exc)) from None
        return index

    def _store_mesh(self, group, mesh, arrays):
        inputs = [np.asarray(arrays[key]) for key in mesh.inputs(arrays)]
        last = self._last_mesh.get(mesh.name)
        if last is not None and all(np.array_equal(a, b) for a, b in zip(inputs, last[0])):
            # No regrid since the last snapshot: hard links to its mesh, which is most
            # of the size a snapshot gains
            for name in mesh.derived(arrays):
                group[name] = last[1][name]
            return
        _store(group, mesh.arrays(arrays))
        self._last_mesh[mesh.name] = ([a.copy() for a in inputs], group)

    def mark_last_good(self):
        """Mark the last snapshot as the last good state of a run a solver stopped
        (attribute ``last_good`` on it); returns the root attributes that say so."""
        index = len(self.snapshots) - 1
        if index < 0 or self.error is not None:
            return {}
        group = self.snapshots[f"{index:06d}"]
        try:
            group.attrs["last_good"] = True
        except _WRITE_ERRORS as exc:
            self._fail(_why(exc))  # close says so
            return {}
        return {"last_good_snapshot": index, "last_good_t": float(group.attrs["t"])}

    def flush(self):
        if self.error is not None:
            raise OutputError(self.error)
        self._write_rows()
        try:
            self.file.flush()
        except _WRITE_ERRORS as exc:
            raise self._fail(_why(exc)) from None
        self._last_flush = time.monotonic()

    def close(self, **attrs):
        """Record final attributes (such as how the run ended) and the wall time since
        the file was opened (``wall_seconds``), and close. Never raises for a failed
        write: after one (here or before), ``ended`` says ``"write failed: ..."`` if it
        can still be written and :attr:`error` holds the message."""
        attrs.setdefault("wall_seconds", time.monotonic() - self._opened)
        try:
            if self.error is None:
                self._write_rows()
        except OutputError:
            pass
        if self.error is not None:
            attrs["ended"] = f"write failed: {self.error}"
        try:
            for key, value in attrs.items():
                self.file.attrs[key] = value
        except _WRITE_ERRORS as exc:
            self._fail(_why(exc))
        try:
            self.file.close()
        except _WRITE_ERRORS as exc:
            self._fail(_why(exc))


def _free_bytes(path):
    """Bytes free to this user on the disk that holds ``path`` (a file to be)."""
    return shutil.disk_usage(os.path.dirname(os.path.abspath(path))).free


def _why(exc):
    """One line for a failed write: the system's reason if it gave one (HDF5's messages
    span lines)."""
    return " ".join(str(getattr(exc, "strerror", None) or exc).split())


def _quietly():
    # best effort: the undo of a failed write may fail too, and must not hide it
    return contextlib.suppress(OSError, RuntimeError, KeyError)


def _store(group, arrays):
    for key, value in arrays.items():
        group.create_dataset(key, data=np.asarray(value), compression="gzip",
                             compression_opts=1, shuffle=True)
    return group


def complete_snapshots(f):
    """The snapshot groups of the open run file ``f`` that were written whole, in order
    (every one in a file of the format before the ``complete`` mark)."""
    legacy = "format" not in f.attrs
    return [g for _, g in sorted(f["snapshots"].items())
            if legacy or g.attrs.get("complete", False)]


def snapshot_arrays(group):
    """The datasets of a snapshot group (its ``resume`` group left out)."""
    return {k: v[()] for k, v in group.items() if isinstance(v, h5py.Dataset)}


def _add_meshes(group, meshes):
    """Store the datasets of ``meshes`` that the snapshot ``group`` lacks (a run file
    written before there were XDMF files)."""
    for mesh in meshes:
        if not all(name in group for name in mesh.derived(group)):
            _store(group, mesh.arrays(group))


def write_xdmf(path, meshes=None):
    """Write the XDMF beside an existing run file, first adding the meshes' datasets
    that its snapshots lack.

    Parameters
    ----------
    path : str or Path
        The run file.
    meshes : tuple, optional
        Default: those of the file's solver.

    Returns
    -------
    pathlib.Path, int
        The XDMF written and the number of snapshots it lists (the whole ones).

    Raises
    ------
    OSError
        When the file cannot be read, or lacks datasets and cannot be written.
    KeyError
        When its solver is unknown.
    ValueError
        When it is not a run file, or its solver has no meshes.
    """
    from .solvers import get

    with h5py.File(path, "r") as f:
        if "snapshots" not in f or "solver" not in f.attrs:
            raise ValueError(f"{path}: not a phasetumour run file")
        solver = str(f.attrs["solver"])
        meshes = get(solver).meshes if meshes is None else tuple(meshes)
        stored = all(name in group for group in complete_snapshots(f)
                     for mesh in meshes for name in mesh.derived(group))
    if not meshes:
        raise ValueError(f"{path}: the {solver} solver shows nothing in an XDMF file")
    writer = XdmfWriter(path, meshes)
    with h5py.File(path, "r" if stored else "a") as f:
        snapshots = complete_snapshots(f)
        for group in snapshots:
            _add_meshes(group, meshes)
            writer.add(group)
    writer.write()
    return writer.path, len(snapshots)


def read_history(path):
    """The history group as a dict of arrays."""
    with h5py.File(path, "r") as f:
        return {k: f["history"][k][()] for k in f["history"]}


def read_scenario_text(path):
    """The scenario TOML the run was made with."""
    with h5py.File(path, "r") as f:
        return str(f.attrs["scenario"])


@dataclass
class Snapshot:
    """One stored snapshot: its time and arrays (``x``, ``y``, ``h``, ``phi``, ``u`` for the
    phase field; ``X``, ``u_vertices`` and the bulk cells for the parametric solver).
    ``cache`` keeps quantities derived from the arrays (the interface) for reuse."""

    t: float
    arrays: dict
    cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __getitem__(self, key):
        return self.arrays[key]


@dataclass
class RunFile:
    """A run file read whole: scenario (validated), solver, history and snapshots."""

    path: str
    scenario: object
    solver: str
    history: dict
    snapshots: list

    @property
    def name(self):
        return self.scenario.name

    def nearest(self, times):
        """The snapshots closest to each of ``times`` (in that order, repeats dropped)."""
        stored = np.array([s.t for s in self.snapshots])
        picked = []
        for t in times:
            k = int(np.argmin(np.abs(stored - t)))
            if k not in picked:
                picked.append(k)
        return [self.snapshots[k] for k in picked]


def read_run(path):
    """Read a run file for plotting.

    Raises
    ------
    OSError
        When ``path`` is not a readable HDF5 file.
    ValueError
        When it is not a phasetumour run file (no scenario, no snapshots group).
    """
    from ..scenario import ScenarioError, loads_scenario

    with h5py.File(path, "r") as f:
        if "scenario" not in f.attrs or "snapshots" not in f or "history" not in f:
            raise ValueError(f"{path}: not a phasetumour run file")
        try:
            scenario = loads_scenario(str(f.attrs["scenario"]))
        except ScenarioError as exc:
            raise ValueError(f"{path}: its scenario does not load: {exc}") from None
        solver = str(f.attrs.get("solver", scenario.solver))
        history = {k: f["history"][k][()] for k in f["history"]}
        snapshots = [Snapshot(float(g.attrs["t"]), snapshot_arrays(g))
                     for g in complete_snapshots(f)]
    return RunFile(str(path), scenario, solver, history, snapshots)
