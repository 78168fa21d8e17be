r"""Quadtree leaves on the uniform finest lattice, and the zero level set traced there.

The leaves of a quadtree on :math:`D = [-b, b]^2` are given as arrays: centres ``x``,
``y`` and sizes ``h`` (a snapshot's, or a live grid's). Cells of one size tile a
uniform lattice of that size, so a leaf covers a block of ``ratio`` x ``ratio`` finest
cells, and copying its value there gives the piecewise-constant field on the finest
lattice with no resampling. Every cell of the diffuse interface is a finest cell, so
the zero level set of :math:`\varphi` is traced (by contourpy) on the window of that
lattice around the band, where the coarser leaves hold :math:`\varphi = \pm 1`. The
live solver, the pictures and the distances between fronts all use this one tracer.
"""

import contourpy
import numpy as np

__all__ = ["lattice_index", "finest_raster", "band_window", "zero_level_set"]


def lattice_index(x, y, h, x0, y0):
    """Column and row of the cells with centres ``(x, y)`` on the lattice of size ``h``
    whose cell (0, 0) has its lower-left corner at ``(x0, y0)``."""
    return (np.floor((x - x0) / h).astype(np.int64), np.floor((y - y0) / h).astype(np.int64))


def finest_raster(x, y, h, values, box, window=None):
    """The leaves' values on the finest lattice of ``D``: centres ``xc``, ``yc`` and
    ``z[j, i]``.

    ``window = (i0, i1, j0, j1)``, in finest-lattice indices, restricts the raster to
    those columns and rows.
    """
    x, y, h, values = (np.asarray(a, dtype=float) for a in (x, y, h, values))
    fine = h.min()
    n = int(round(2 * box / fine))
    i0, i1, j0, j1 = (0, n, 0, n) if window is None else window
    z = np.full((j1 - j0, i1 - i0), np.nan)  # stays NaN only where the leaves do not tile D
    for size in np.unique(h):
        sel = np.isclose(h, size, rtol=1e-9, atol=0.0)
        ratio = int(round(size / fine))
        i, j = lattice_index(x[sel], y[sel], size, -box, -box)
        # the leaves whose block of ratio x ratio fine cells meets the window
        near = ((i + 1) * ratio > i0) & (i * ratio < i1) & ((j + 1) * ratio > j0) & (j * ratio < j1)
        i, j, v = i[near], j[near], values[sel][near]
        for di in range(ratio):
            for dj in range(ratio):
                ii, jj = i * ratio + di - i0, j * ratio + dj - j0
                inside = (ii >= 0) & (ii < i1 - i0) & (jj >= 0) & (jj < j1 - j0)
                z[jj[inside], ii[inside]] = v[inside]
    centres = -box + (np.arange(n) + 0.5) * fine
    return centres[i0:i1], centres[j0:j1], z


def band_window(x, y, h, phi, box, pad=2):
    """Finest-lattice indices ``(i0, i1, j0, j1)`` of the band ``|phi| < 1`` plus ``pad``
    cells on every side (clipped to ``D``), or ``None`` when there is no band."""
    x, y, h, phi = (np.asarray(a, dtype=float) for a in (x, y, h, phi))
    band = np.abs(phi) < 1.0
    if not band.any():
        return None
    fine = h.min()
    n = int(round(2 * box / fine))
    i, j = lattice_index(x[band], y[band], fine, -box, -box)
    return (max(i.min() - pad, 0), min(i.max() + pad + 1, n),
            max(j.min() - pad, 0), min(j.max() + pad + 1, n))


def zero_level_set(x, y, h, phi, box):
    """The lines of :math:`\\varphi = 0` as a list of (n, 2) arrays; a closed line
    repeats its first point."""
    window = band_window(x, y, h, phi, box)
    if window is None:
        return []
    xc, yc, z = finest_raster(x, y, h, phi, box, window)
    return list(contourpy.contour_generator(xc, yc, z).lines(0.0))
