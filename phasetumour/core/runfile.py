"""HDF5 run files: the layout every solver writes and every reader relies on.

Root attributes ``scenario`` (the TOML text as run), ``solver``, ``version``, and at the
end ``ended`` (why the run stopped) and ``wall_seconds``; group
``history`` of 1-D float datasets extended every step; groups ``snapshots/000000``, ...
each with attribute ``t`` and 1-D datasets of cell (or vertex) values.
"""

import time
import tomllib
from dataclasses import dataclass, field

import h5py
import numpy as np

from .. import __version__
from .errors import UserError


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
    """Write one run file, flushing the history at most every ``flush_seconds``."""

    def __init__(self, path, scenario_text, solver, flush_seconds=1.0):
        self.path = str(path)
        _refuse_if_in_use(self.path)
        self.file = h5py.File(self.path, "w")
        self.file.attrs["scenario"] = scenario_text
        self.file.attrs["solver"] = solver
        self.file.attrs["version"] = __version__
        self.history = self.file.create_group("history")
        self.snapshots = self.file.create_group("snapshots")
        self.flush_seconds = flush_seconds
        self._rows = []
        self._last_flush = self._opened = time.monotonic()

    def append_history(self, row):
        """Add one row (a mapping of names to floats). Rows are buffered and written in
        blocks at every flush: one HDF5 write per dataset per step cost 4 ms."""
        self._rows.append(row)
        if time.monotonic() - self._last_flush > self.flush_seconds:
            self.flush()

    def _write_rows(self):
        if not self._rows:
            return
        for key in self._rows[0]:
            if key not in self.history:
                self.history.create_dataset(key, shape=(0,), maxshape=(None,),
                                            dtype="f8", chunks=(1024,))
            ds = self.history[key]
            start = ds.shape[0]
            ds.resize((start + len(self._rows),))
            ds[start:] = [row[key] for row in self._rows]
        self._rows = []

    def write_snapshot(self, t, arrays):
        """Store the arrays of one snapshot at time ``t``; returns its index."""
        index = len(self.snapshots)
        group = self.snapshots.create_group(f"{index:06d}")
        group.attrs["t"] = float(t)
        for key, value in arrays.items():
            group.create_dataset(key, data=np.asarray(value), compression="gzip",
                                 compression_opts=1, shuffle=True)
        self.flush()
        return index

    def flush(self):
        self._write_rows()
        self.file.flush()
        self._last_flush = time.monotonic()

    def close(self, **attrs):
        """Record final attributes (such as how the run ended) and the wall time since
        the file was opened (``wall_seconds``), and close."""
        self._write_rows()
        attrs.setdefault("wall_seconds", time.monotonic() - self._opened)
        for key, value in attrs.items():
            self.file.attrs[key] = value
        self.file.close()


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
