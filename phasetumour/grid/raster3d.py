r"""Octree leaves on the uniform finest lattice, inside a window, and at a plane.

The leaves of an octree on :math:`D = [-b, b]^3` are given as arrays: centres ``x``,
``y``, ``z`` and sizes ``h`` (a snapshot's, or a live grid's). As in 2D
(:mod:`phasetumour.grid.raster`), cells of one size tile a uniform lattice of that size,
so a leaf of size ``r`` times the finest covers an ``r x r x r`` block of finest cells
and copying its value there gives the piecewise-constant field with no resampling. A
raster of the whole box is far too large in 3D (a 256^3 lattice is 134 MB of float64),
so :func:`finest_raster_3d` fills only a window, in practice the bounding box of the
band :math:`|\varphi| < 1` (:func:`band_window_3d`), and its memory is that of the window.

:func:`plane_section` cuts the leaves with a plane :math:`z = z_0`: the leaves that the
plane crosses tile the square :math:`[-b, b]^2` as a quadtree does, so the 2D rasters
and the 2D zero-contour tracer take the section as they are.
"""

import numpy as np

__all__ = ["finest_raster_3d", "band_window_3d", "plane_section", "window_origin"]


def _lattice_index(c, h, box):
    """Index of the cells with centre coordinate ``c`` on the lattice of size ``h``."""
    return np.floor((c + box) / h).astype(np.int64)


def finest_raster_3d(x, y, z, h, values, box, window=None):
    """The leaves' values on the finest lattice of ``D`` inside ``window``.

    Parameters
    ----------
    x, y, z, h, values : array_like
        Centres, sizes and values of the leaves, which tile ``D``.
    box : float
        Half-width of ``D``.
    window : tuple of int, optional
        ``(i0, i1, j0, j1, k0, k1)``, finest-lattice indices along x, y and z (ends
        excluded); the whole lattice when None (only for small trees).

    Returns
    -------
    ndarray
        ``V[i, j, k]``, the value of the leaf holding the finest cell with centre
        ``(-b + (i0 + i + 1/2) h, ...)``; NaN where no leaf is (leaves that do not tile).
    """
    x, y, z, h, values = (np.asarray(a, dtype=float) for a in (x, y, z, h, values))
    fine = h.min()
    n = int(round(2 * box / fine))
    window = (0, n, 0, n, 0, n) if window is None else window
    lo, hi = np.array(window[0::2]), np.array(window[1::2])
    raster = np.full(tuple(hi - lo), np.nan)
    for size in np.unique(h):
        sel = np.isclose(h, size, rtol=1e-9, atol=0.0)
        ratio = int(round(size / fine))
        index = np.stack([_lattice_index(c[sel], size, box) for c in (x, y, z)])
        # this level's lattice cells that meet the window
        first, last = lo // ratio, (hi - 1) // ratio + 1
        near = np.all((index >= first[:, None]) & (index < last[:, None]), axis=0)
        if not near.any():
            continue
        image = np.full(tuple(last - first), np.nan)
        image[tuple(index[:, near] - first[:, None])] = values[sel][near]
        # each finest cell of the window looks up its block on this level: the
        # gathered array has the window's shape, whatever the ratio
        lookup = [np.arange(a, b) // ratio - f for a, b, f in zip(lo, hi, first)]
        block = image[np.ix_(*lookup)]
        here = ~np.isnan(block)
        raster[here] = block[here]
    return raster


def window_origin(window, h_fine, box):
    """Centre of the window's first finest cell, ``(x, y, z)``."""
    return tuple(-box + (window[2 * a] + 0.5) * h_fine for a in range(3))


def band_window_3d(x, y, z, h, phi, box, pad=2):
    """Finest-lattice indices ``(i0, i1, j0, j1, k0, k1)`` of the band ``|phi| < 1``
    plus ``pad`` cells on every side (clipped to ``D``), or ``None`` when there is no
    band. With ``pad >= 1`` no zero level crosses the window's faces unless the band
    reaches the edge of ``D``, so the surface traced in it is closed."""
    x, y, z, h, phi = (np.asarray(a, dtype=float) for a in (x, y, z, h, phi))
    band = np.abs(phi) < 1.0
    if not band.any():
        return None
    fine = h.min()
    n = int(round(2 * box / fine))
    out = []
    for c in (x, y, z):
        # a band cell is not always a finest cell (a coarse leaf at phi = 0.99): its
        # whole extent counts
        lo = _lattice_index(c[band] - 0.5 * h[band] + 0.5 * fine, fine, box)
        hi = _lattice_index(c[band] + 0.5 * h[band] - 0.5 * fine, fine, box)
        out += [max(int(lo.min()) - pad, 0), min(int(hi.max()) + pad + 1, n)]
    return tuple(out)


def plane_section(x, y, z, h, values, z0=0.0):
    """The leaves that the plane ``z = z0`` crosses, as 2D leaves ``(x, y, h, values)``.

    A leaf is crossed when ``z - h/2 <= z0 < z + h/2``: a plane on a face between two
    layers of leaves (``z0 = 0`` always is one) takes the layer above, and the top face
    of ``D`` the layer below it, so that every point of the square lies in one leaf.
    """
    x, y, z, h, values = (np.asarray(a, dtype=float) for a in (x, y, z, h, values))
    # a plane within rounding of a face is on it: centres and sizes carry the rounding
    # of -b + (k + 1/2) h
    tol = 1e-9 * h.min()
    bottom, top = z - 0.5 * h - tol, z + 0.5 * h - tol
    crossed = (bottom <= z0) & (z0 < top)
    if not crossed.any():  # the top face of D
        crossed = np.abs(top + tol - z0) <= tol
    return x[crossed], y[crossed], h[crossed], values[crossed]
