"""HDF5 run files: the layout every solver writes and every reader relies on.

Root attributes ``scenario`` (the TOML text as run), ``solver``, ``version``, and at the
end ``ended`` (why the run stopped) and ``wall_seconds``; group
``history`` of 1-D float datasets extended every step; groups ``snapshots/000000``, ...
each with attribute ``t`` and 1-D datasets of cell (or vertex) values.
"""

import contextlib
import os
import shutil
import time
import tomllib
from dataclasses import dataclass, field

import h5py
import numpy as np

from .. import __version__
from .errors import OutputError, UserError

#: Bytes kept free on the disk of a run file, beyond the raw size of what is written
#: next: HDF5 that meets a full disk part way through a write left itself unable to
#: flush (a segmentation fault, on a full tmpfs), so the writer stops before.
RESERVE = 1 << 20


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
    """Write one run file, flushing the history at most every ``flush_seconds``.

    A write that fails (a full disk: less than :data:`RESERVE` bytes free beyond what
    is written next, or an ``OSError`` of HDF5) raises :class:`OutputError` and leaves
    the file as the last flush wrote it: a snapshot written in part is removed, history
    columns keep their common length. The writer then writes nothing more, and
    :meth:`close` records ``ended = "write failed: ..."`` if it can; ``error`` holds
    the message.
    """

    def __init__(self, path, scenario_text, solver, flush_seconds=1.0):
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
            self.history = self.file.create_group("history")
            self.snapshots = self.file.create_group("snapshots")
        except BaseException:
            self.file.close()
            raise
        self.flush_seconds = flush_seconds
        self._rows = []
        self._last_flush = self._opened = time.monotonic()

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
        except (OSError, RuntimeError) as exc:
            for key, start in lengths.items():  # every column as long as before
                with _quietly():
                    self.history[key].resize((start,))
            raise self._fail(_why(exc)) from None
        self._rows = []

    def write_snapshot(self, t, arrays):
        """Store the arrays of one snapshot at time ``t``; returns its index."""
        if self.error is not None:
            raise OutputError(self.error)
        arrays = {key: np.asarray(value) for key, value in arrays.items()}
        self._reserve(sum(a.nbytes for a in arrays.values()))
        index = len(self.snapshots)
        name = f"{index:06d}"
        try:
            group = self.snapshots.create_group(name)
            group.attrs["t"] = float(t)
            for key, value in arrays.items():
                group.create_dataset(key, data=value, compression="gzip",
                                     compression_opts=1, shuffle=True)
        except (OSError, RuntimeError) as exc:
            with _quietly():  # no snapshot in part
                del self.snapshots[name]
            raise self._fail(_why(exc)) from None
        self.flush()
        return index

    def flush(self):
        if self.error is not None:
            raise OutputError(self.error)
        self._write_rows()
        try:
            self.file.flush()
        except (OSError, RuntimeError) as exc:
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
        except (OSError, RuntimeError) as exc:
            self._fail(_why(exc))
        try:
            self.file.close()
        except (OSError, RuntimeError) as exc:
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


def read_history(path):
    """The history group as a dict of arrays."""
    with h5py.File(path, "r") as f:
        return {k: f["history"][k][()] for k in f["history"]}


def read_scenario_text(path):
    """The scenario TOML the run was made with."""
    with h5py.File(path, "r") as f:
        return str(f.attrs["scenario"])


def summary(path):
    """A few lines describing a run file, for ``python -m phasetumour show``."""
    lines = []
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
        try:
            name = tomllib.loads(str(attrs.get("scenario", ""))).get("name", "?")
        except tomllib.TOMLDecodeError:
            name = "?"
        lines.append(f"{path}: scenario {name!r}, solver {attrs.get('solver')}, "
                     f"phasetumour {attrs.get('version')}, ended: {attrs.get('ended', 'unknown')}")
        hist = f["history"]
        if "t" in hist and hist["t"].shape[0]:
            t = hist["t"][()]
            lines.append(f"history: {t.size} rows, t = {t[0]:g} .. {t[-1]:g}")
            for key in ("area", "perimeter", "radius", "cells"):
                if key in hist:
                    v = hist[key][()]
                    lines.append(f"  {key:<10} first {v[0]:.6g}  last {v[-1]:.6g}  "
                                 f"min {v.min():.6g}  max {v.max():.6g}")
            if "mass_residual" in hist and np.isfinite(hist["mass_residual"][()]).any():
                r = np.abs(hist["mass_residual"][()])
                r = r[np.isfinite(r)]
                lines.append(f"  mass_residual |d area/dt - (Q perimeter - area + gamma "
                             f"int kappa)|: mean {r.mean():.3g}  max {r.max():.3g}")
        snaps = sorted(f["snapshots"].items())
        times = ", ".join(f"{g.attrs['t']:g}" for _, g in snaps)
        lines.append(f"snapshots: {len(snaps)} at t = {times}")
        if snaps:
            last = snaps[-1][1]
            lines.append("  last: " + ", ".join(f"{k} {last[k].shape}" for k in last))
    return "\n".join(lines)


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
        snapshots = [Snapshot(float(g.attrs["t"]), {k: g[k][()] for k in g})
                     for _, g in sorted(f["snapshots"].items())]
    return RunFile(str(path), scenario, solver, history, snapshots)
