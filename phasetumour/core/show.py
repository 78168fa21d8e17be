"""What ``python -m phasetumour show FILE.h5`` prints about a run file.

The history columns keep their 2D names in every dimension (``area``, ``perimeter``,
``radius``: the stepper's row is the same, and every reader of the history with it), so
for a 3D run this names them as what they are there: ``area`` is the volume,
``perimeter`` the surface area, ``radius`` that of the sphere of equal volume; and it
says what the octree of the last snapshot is (its leaves, finest and coarsest cell),
which the history's ``cells`` alone does not.
"""

import tomllib

import h5py
import numpy as np

from .runfile import complete_snapshots, snapshot_arrays

__all__ = ["summary"]

#: History columns shown, with what they are in 3D.
_COLUMNS_3D = {"area": "volume", "perimeter": "surface area",
               "radius": "sphere of equal volume", "cells": "octree leaves"}


def _scenario(attrs):
    """The stored scenario as a dict ({} when it does not parse)."""
    try:
        return tomllib.loads(str(attrs.get("scenario", "")))
    except tomllib.TOMLDecodeError:
        return {}


def _grid_line(dimension, last):
    """The grid of the last snapshot in 3D: the octree's leaves and its finest cell, or
    for the parametric solver the triangulated surface and the uniform bulk grid."""
    if dimension != 3:
        return []
    if last is None or "h" not in last or not last["h"].size:
        return ["dimension: 3"]
    h = last["h"]
    if "triangles" in last:
        return [f"dimension: 3, surface of {len(last['X'])} vertices and "
                f"{len(last['triangles'])} triangles, {h.size} cut cells of {h.min():g} "
                "in the last snapshot"]
    return [f"dimension: 3, octree of {h.size} cells, finest cell {h.min():g} "
            f"(coarsest {h.max():g}) in the last snapshot"]


def summary(path):
    """A few lines describing the run file ``path``.

    Parameters
    ----------
    path : str or Path
        A run file (:mod:`phasetumour.core.runfile`).

    Returns
    -------
    str
        The lines, joined: scenario, solver, version and how the run ended; in 3D the
        dimension and the octree; the history's range and its main columns (named as
        what they are in 3D); the mass-balance residual; the whole snapshots.

    Raises
    ------
    OSError, KeyError
        When the file is not a readable run file.
    """
    lines = []
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
        doc = _scenario(attrs)
        snaps = complete_snapshots(f)
        last = snapshot_arrays(snaps[-1]) if snaps else None
        # the scenario says; a snapshot holding z is 3D if its scenario does not parse
        dimension = doc.get("dimension", 3 if last is not None and "z" in last else 2)
        lines.append(f"{path}: scenario {doc.get('name', '?')!r}, "
                     f"solver {attrs.get('solver')}, phasetumour {attrs.get('version')}, "
                     f"ended: {attrs.get('ended', 'unknown')}")
        lines += _grid_line(dimension, last)
        hist = f["history"]
        if "t" in hist and hist["t"].shape[0]:
            t = hist["t"][()]
            lines.append(f"history: {t.size} rows, t = {t[0]:g} .. {t[-1]:g}")
            for key in ("area", "perimeter", "radius", "cells"):
                if key in hist:
                    v = hist[key][()]
                    what = _COLUMNS_3D[key]
                    if last is not None and "triangles" in last and key == "cells":
                        what = "cut cells"  # the parametric solver's uniform grid
                    label = key if dimension != 3 else f"{key} ({what})"
                    width = 10 if dimension != 3 else 32
                    lines.append(f"  {label:<{width}} first {v[0]:.6g}  last {v[-1]:.6g}  "
                                 f"min {v.min():.6g}  max {v.max():.6g}")
            if "mass_residual" in hist and np.isfinite(hist["mass_residual"][()]).any():
                r = np.abs(hist["mass_residual"][()])
                r = r[np.isfinite(r)]
                balance = ("d area/dt - (Q perimeter - area + gamma int kappa)"
                           if dimension != 3 else
                           "d volume/dt - (Q surface - volume + gamma int kappa dA)")
                lines.append(f"  mass_residual |{balance}|: mean {r.mean():.3g}  "
                             f"max {r.max():.3g}")
        times = ", ".join(f"{g.attrs['t']:g}" for g in snaps)
        lines.append(f"snapshots: {len(snaps)} at t = {times}")
        partial = len(f["snapshots"]) - len(snaps)
        if partial:
            lines.append(f"  {partial} snapshot{'s' * (partial > 1)} written in part (the run "
                         "was killed while writing), left out")
        if "last_good_snapshot" in attrs:
            lines.append(f"  the solver stopped: snapshot {int(attrs['last_good_snapshot'])} "
                         f"(t = {float(attrs['last_good_t']):g}) is the last good state")
        if last is not None:
            lines.append("  last: " + ", ".join(f"{k} {v.shape}" for k, v in last.items()))
    return "\n".join(lines)
