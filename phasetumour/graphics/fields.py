r"""Snapshot data as pictures need it: per-level rasters, the finest raster, the interface.

A phase-field snapshot holds the quadtree leaves as centres ``x``, ``y`` and sizes ``h`` on
:math:`D = [-b, b]^2`. Cells of one size tile a uniform lattice of that size, so each
level becomes an image of its own resolution with NaN where its cells are absent; drawn
on top of each other the images show every leaf as its own square, with no resampling.
For contours the leaves are copied onto the finest lattice (a coarse leaf fills the fine
cells it covers) by :mod:`phasetumour.grid.raster`, the one tracer of the zero level set.

Nothing here imports matplotlib.
"""

from dataclasses import dataclass

import numpy as np

from ..grid.raster import finest_raster, lattice_index, zero_level_set

__all__ = ["Level", "levels", "finest_raster", "zero_level_set", "uniform_raster"]


@dataclass
class Level:
    """Cells of one size as an image: ``values[j, i]`` is the cell with centre
    ``(x0 + (i + 1/2) h, y0 + (j + 1/2) h)``, NaN where there is none; ``extent`` is
    (left, right, bottom, top) for ``imshow``."""

    h: float
    values: np.ndarray
    extent: tuple


def levels(x, y, h, values, box):
    """One :class:`Level` per distinct cell size of a quadtree snapshot, coarsest first."""
    x, y, h, values = (np.asarray(a, dtype=float) for a in (x, y, h, values))
    out = []
    for size in np.unique(h)[::-1]:
        sel = np.isclose(h, size, rtol=1e-9, atol=0.0)
        n = int(round(2 * box / size))
        image = np.full((n, n), np.nan)
        i, j = lattice_index(x[sel], y[sel], size, -box, -box)
        image[j, i] = values[sel]
        out.append(Level(float(size), image, (-box, box, -box, box)))
    return out


def uniform_raster(x, y, h, values):
    """Cells of one size (the parametric solver's bulk cells) as a :class:`Level`
    covering their bounding box."""
    x, y, values = (np.asarray(a, dtype=float) for a in (x, y, values))
    h = float(np.asarray(h).flat[0])
    x0, y0 = x.min() - h / 2, y.min() - h / 2
    i, j = lattice_index(x, y, h, x0, y0)
    image = np.full((j.max() + 1, i.max() + 1), np.nan)
    image[j, i] = values
    return Level(h, image, (x0, x0 + image.shape[1] * h, y0, y0 + image.shape[0] * h))
