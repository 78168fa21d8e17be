"""Drawing one snapshot on one matplotlib axis: the pressure, the phase field, the
interface and, on request, the cells.

Colours follow the paper's pictures: the pressure in a sequential map with a colour bar,
the phase field red (tissue, phi = 1) to blue (phi = -1), the interface in black (the
zero level set of phi, or the polygon of the parametric solver).
"""

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.patches import PathPatch
from matplotlib.path import Path

from .fields import levels, uniform_raster, zero_level_set

U_CMAP = "viridis"
PHI_CMAP = "RdBu_r"


def is_phase_field(snapshot):
    return "phi" in snapshot.arrays


def interface_lines(snapshot, box):
    """The interface of a snapshot as a list of (n, 2) arrays, traced once per snapshot
    (limits, panels and distances all ask for it)."""
    lines = snapshot.cache.get("interface")
    if lines is None:
        if is_phase_field(snapshot):
            s = snapshot
            lines = zero_level_set(s["x"], s["y"], s["h"], s["phi"], box)
        else:
            X = snapshot["X"]
            lines = [np.vstack([X, X[:1]])]
        snapshot.cache["interface"] = lines
    return lines


def limits(snapshots, box, margin=0.15):
    """Square axis limits that hold the interface of every snapshot, plus a margin."""
    points = [np.vstack(lines) for s in snapshots if (lines := interface_lines(s, box))]
    if not points:
        return (-box, box), (-box, box)
    p = np.vstack(points)
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo).max() * (1 + margin) + 1e-3
    if box is not None:
        half = min(half, box)
    return (centre[0] - half, centre[0] + half), (centre[1] - half, centre[1] + half)


def _draw_levels(ax, lv, cmap, vmin, vmax, clip=None):
    image = None
    for level in lv:
        image = ax.imshow(level.values, origin="lower", extent=level.extent,
                          interpolation="nearest", cmap=cmap, vmin=vmin, vmax=vmax)
        if clip is not None:
            image.set_clip_path(clip)
    return image


def u_range(snapshots):
    """Common colour range of the pressure over snapshots (in the tissue only)."""
    lo, hi = np.inf, -np.inf
    for s in snapshots:
        u = s["u"][s["phi"] >= 0] if is_phase_field(s) else s["u"]
        u = u[np.isfinite(u)]
        if u.size:
            lo, hi = min(lo, u.min()), max(hi, u.max())
    if not lo <= hi:  # no tissue in any snapshot
        return 0.0, 1.0
    return (lo, hi) if lo < hi else (lo - 1e-9, hi + 1e-9)


def draw_u(ax, snapshot, box, vmin=None, vmax=None, grid=False):
    """The pressure in the tissue, on the solver's own cells, with the interface."""
    if is_phase_field(snapshot):
        s = snapshot
        u = np.where(s["phi"] >= 0, s["u"], np.nan)
        image = _draw_levels(ax, levels(s["x"], s["y"], s["h"], u, box), U_CMAP, vmin, vmax)
    else:
        s = snapshot
        # the interface's closed curves: the polygon, or a 3D front's section (its loops)
        lines = interface_lines(snapshot, box)
        path = Path.make_compound_path(*(Path(line, closed=True) for line in lines)) \
            if lines else Path(np.zeros((1, 2)))
        patch = PathPatch(path, transform=ax.transData, facecolor="none", edgecolor="none")
        ax.add_patch(patch)
        image = _draw_levels(ax, [uniform_raster(s["x"], s["y"], s["h"], s["u"])], U_CMAP,
                             vmin, vmax, clip=patch)
    draw_interface(ax, snapshot, box)
    if grid:
        draw_cells(ax, snapshot)
    return image


def draw_phi(ax, snapshot, box, grid=False):
    """The phase field, red (phi = 1) to blue (phi = -1), with its zero level set."""
    s = snapshot
    image = _draw_levels(ax, levels(s["x"], s["y"], s["h"], s["phi"], box), PHI_CMAP,
                         -1.0, 1.0)
    draw_interface(ax, snapshot, box)
    if grid:
        draw_cells(ax, snapshot)
    return image


def draw_interface(ax, snapshot, box, color="k", lw=1.0, label=None):
    lines = interface_lines(snapshot, box)
    ax.add_collection(LineCollection(lines, colors=color, linewidths=lw, label=label))


def draw_cells(ax, snapshot, color="0.35", lw=0.15):
    """Cell outlines: the quadtree leaves, or the parametric solver's bulk cells."""
    x, y = snapshot["x"], snapshot["y"]
    h = np.broadcast_to(snapshot["h"], x.shape)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * 0.5
    squares = np.stack([x[:, None] + corners[None, :, 0] * h[:, None],
                        y[:, None] + corners[None, :, 1] * h[:, None]], axis=-1)
    ax.add_collection(LineCollection(squares, colors=color, linewidths=lw))


def finish_axis(ax, xlim, ylim, title):
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)
