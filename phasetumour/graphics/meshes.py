"""The paper's figure f:meshes: an enlarged section of both solvers' meshes at one time.

Left, the quadtree leaves of the phase field over phi (fine cells in the band
``|phi| < 1``, larger inside and larger still outside); right, the cut-cell grid of the
parametric pressure solve with the polygon and its vertices. Both windows are the same
square, centred on the point of the phase field's interface furthest to the right (the
paper's picture is of a tip), so the two meshes can be compared cell for cell.
"""

import matplotlib.pyplot as plt
import numpy as np

from . import panels
from .compare import matching_times
from .figures import box_of

LABEL = "f:meshes"
SOURCE = "image_a10b01_old"  # the paper shows the meshes of this figure's runs at t = 45


def window(snapshot, box, half_width):
    """(xlim, ylim) of a square of ``half_width`` about the interface's rightmost point."""
    lines = panels.interface_lines(snapshot, box)
    if not lines:  # no tissue left: centre on the origin
        return (-half_width, half_width), (-half_width, half_width)
    points = np.vstack(lines)
    x, y = points[np.argmax(points[:, 0])]
    return (x - half_width, x + half_width), (y - half_width, y + half_width)


def mesh_figure(pf, pm, t=None, half_width=None):
    """Both meshes at time ``t`` (default: the last time both runs stored).

    Parameters
    ----------
    pf, pm : RunFile
        The phase-field and the parametric run of one scenario.
    half_width : float, optional
        Half the side of the window; default 50 of the finest phase-field cells, enough
        to show the fine band and the coarser cells on both sides of it.

    Raises
    ------
    ValueError
        When the runs stored no common time.
    """
    common = matching_times(pf, pm)
    if not common:
        raise ValueError(f"{pf.path} and {pm.path} stored no snapshot at a common time")
    t = common[-1] if t is None else t
    a, b = pf.nearest([t])[0], pm.nearest([t])[0]
    box = box_of(pf)
    if half_width is None:
        half_width = 50 * float(np.min(a["h"]))
    xlim, ylim = window(a, box, half_width)
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.4, 4.2), constrained_layout=True)
    panels.draw_phi(left, a, box)
    panels.draw_cells(left, a, color="k", lw=0.3)
    panels.finish_axis(left, xlim, ylim, f"phase field, t = {a.t:g}: quadtree leaves")
    panels.draw_cells(right, b, lw=0.3)
    panels.draw_interface(right, b, None, color="tab:red", lw=1.0)
    right.plot(b["X"][:, 0], b["X"][:, 1], "o", ms=2.5, color="tab:red")
    panels.finish_axis(right, xlim, ylim, f"parametric, t = {b.t:g}: bulk cells, vertices")
    return fig
