"""The morphology atlas of a sweep: the final front of every run as a thumbnail on the
grid of two swept keys, filled in the colour of its label, over the region where the
linear theory says the circle is unstable (:mod:`phasetumour.analysis.stability`).

The thumbnails share one scale, so their sizes compare; the grid is by index (equal
cells whatever the spacing of the values), and the stability boundary, computed on a
fine grid of the values, is mapped onto it between the grid's values (in log where
every value is positive).
"""

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Patch, PathPatch
from matplotlib.path import Path as MplPath

from ..analysis.stability import MODE, rate_on_grid

__all__ = ["COLOURS", "Panel", "draw_atlas"]

COLOURS = {"round": "tab:blue", "elongating": "tab:orange", "tip-splitting": "tab:red",
           "merged": "tab:purple", "shrinking": "tab:grey"}
FAILED = "white"
UNSTABLE = "#f4dcdc"
FINDING = "red"


def _index_map(values):
    """value -> position on the index axis, linear between the grid's values (in log
    when they are all positive)."""
    values = np.asarray(values, dtype=float)
    log = bool(np.all(values > 0))
    key = np.log(values) if log else values

    def position(v):
        v = np.log(np.asarray(v, dtype=float)) if log else np.asarray(v, dtype=float)
        p = np.interp(v, key, np.arange(values.size))
        # past the ends, the end steps continued (the inverse of _fine)
        p = np.where(v < key[0], (v - key[0]) / (key[1] - key[0]), p)
        return np.where(v > key[-1], values.size - 1 + (v - key[-1]) / (key[-1] - key[-2]), p)
    return position


def _path(polygons, centre, scale, offset):
    vertices, codes = [], []
    for polygon in polygons:
        for ring in (polygon.exterior, *polygon.interiors):
            xy = (np.asarray(ring.coords) - centre) * scale + offset
            vertices.append(xy)
            codes.append([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2)
                         + [MplPath.CLOSEPOLY])
    return MplPath(np.vstack(vertices), np.concatenate(codes))


def _panel(ax, cells, xs, ys, x_key, y_key, boundary, scale):
    """One atlas: ``cells`` maps (i, j) to (label, polygons or None, whether a finding)."""
    ax.set_xlim(-0.5, len(xs) - 0.5)
    ax.set_ylim(-0.5, len(ys) - 0.5)
    if boundary is not None:
        fine_x, fine_y, rate = boundary
        px, py = _index_map(xs)(fine_x), _index_map(ys)(fine_y)
        if np.nanmax(rate) > 0:
            ax.contourf(px, py, rate, levels=[0, np.inf], colors=[UNSTABLE], zorder=0)
        if np.nanmin(rate) < 0 < np.nanmax(rate):
            ax.contour(px, py, rate, levels=[0], colors="k", linestyles="--", linewidths=1)
    for (i, j), (label, polygons, finding) in cells.items():
        if not polygons:
            ax.text(i, j, "no file" if polygons is None else "vanished", ha="center",
                    va="center", fontsize=6, color="0.3")
            continue
        lo, hi = _bounds(polygons)
        path = _path(polygons, (lo + hi) / 2, scale, np.array([i, j], dtype=float))
        # a run that disagrees with the linear theory is outlined in red
        ax.add_patch(PathPatch(path, facecolor=COLOURS.get(label, FAILED),
                               edgecolor=FINDING if finding else "k",
                               linewidth=1.8 if finding else 0.6, alpha=0.85, zorder=2))
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
    ax.set_xlabel(x_key)
    ax.set_ylabel(y_key)
    ax.set_aspect("equal")


@dataclass
class Panel:
    """One atlas: its title, its cells ``{(i, j): (label, polygons, finding)}`` (polygons
    ``None`` for a run without a file; ``finding`` when it disagrees with the theory), the values ``xs`` and ``ys`` of the two keys, and for the
    stability boundary a row with the other model parameters (``None``: no boundary,
    the keys are not both model parameters) and the radius of ``radius = "initial"``."""

    title: str
    cells: dict
    xs: list
    ys: list
    fixed: dict | None = None
    radius_initial: float = float("nan")


def _extent(panels):
    """The largest width or height of a final region: one scale for every thumbnail."""
    sizes = [max(hi[0] - lo[0], hi[1] - lo[1]) for panel in panels
             for _, polygons, _ in panel.cells.values() if polygons
             for lo, hi in [_bounds(polygons)]]
    return max(sizes, default=1.0)


def _bounds(polygons):
    lo = np.min([p.bounds[:2] for p in polygons], axis=0)
    hi = np.max([p.bounds[2:] for p in polygons], axis=0)
    return lo, hi


def _fine(values, n=120):
    """``n`` values that span the axis to the edges of its outer cells (half a step past
    the first and last value, in log where every value is positive)."""
    values = np.asarray(values, dtype=float)
    log = bool(np.all(values > 0))
    key = np.log(values) if log else values
    positions = np.linspace(-0.5, values.size - 0.5, n)
    inner = np.interp(positions, np.arange(values.size), key)
    # np.interp holds the end values: continue the end steps linearly instead
    low, high = positions < 0, positions > values.size - 1
    inner[low] = key[0] + positions[low] * (key[1] - key[0])
    inner[high] = key[-1] + (positions[high] - values.size + 1) * (key[-1] - key[-2])
    return np.exp(inner) if log else inner


def draw_atlas(panels, x_key, y_key, path, radius="steady", title=""):
    """Draw the :class:`Panel` s side by side and save the figure to ``path``."""
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n + 0.5, 4.8), squeeze=False,
                             constrained_layout=True)
    scale = 0.9 / _extent(panels)
    for ax, panel in zip(axes[0], panels):
        boundary = None
        if panel.fixed is not None and len(panel.xs) > 1 and len(panel.ys) > 1:
            fine_x, fine_y = _fine(panel.xs), _fine(panel.ys)
            boundary = (fine_x, fine_y, rate_on_grid(x_key, fine_x, y_key, fine_y,
                                                     panel.fixed, panel.radius_initial,
                                                     radius))
        _panel(ax, panel.cells, panel.xs, panel.ys, x_key, y_key, boundary, scale)
        ax.set_title(panel.title, fontsize=9)
    handles = [Patch(color=c, label=k) for k, c in COLOURS.items()]
    handles.append(Patch(facecolor=UNSTABLE, edgecolor="k", linestyle="--",
                         label=f"mode {MODE} grows at the {radius} radius"))
    handles.append(Patch(facecolor="none", edgecolor=FINDING, linewidth=1.8,
                         label="disagrees with the linear theory"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=7,
               frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
