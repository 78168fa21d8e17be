r"""The tissue region of a stored snapshot, as shapely polygons with holes.

Phase field: the region :math:`\{\varphi > 0\}`, bounded by the zero contour traced as
the pictures trace it (:mod:`phasetumour.grid.raster`: the leaves copied onto the finest
lattice of the band's window, where every cell of the diffuse interface lies), but as
filled contours, so that each component comes with its holes. Parametric: the polygon
``X``.
"""

import contourpy
import numpy as np
import shapely

from ..core.solvers import get
from ..grid.raster import band_window, finest_raster

__all__ = ["region", "snapshot_region"]


def _phase_field_region(x, y, h, phi, box):
    window = band_window(x, y, h, phi, box)
    if window is None:
        # no interface: nothing is tissue, or everything is (a box full of tissue)
        return [] if np.all(phi <= 0) else [shapely.box(-box, -box, box, box)]
    xc, yc, z = finest_raster(x, y, h, phi, box, window)
    generator = contourpy.contour_generator(xc, yc, z, fill_type="OuterOffset")
    points, offsets = generator.filled(0.0, np.inf)
    polygons = []
    for pts, off in zip(points, offsets):
        rings = [pts[a:b] for a, b in zip(off[:-1], off[1:])]
        polygons.append(shapely.Polygon(rings[0], rings[1:]).buffer(0))
    return [g for p in polygons for g in getattr(p, "geoms", [p]) if not g.is_empty]


def snapshot_region(arrays, box=None):
    """The region of one snapshot's arrays: a list of shapely Polygons.

    Parameters
    ----------
    arrays : dict
        A snapshot's datasets: ``x``, ``y``, ``h``, ``phi`` (phase field) or ``X``
        (parametric polygon).
    box : float, optional
        Half-width of the phase field's square (needed with ``phi``).
    """
    if "z" in arrays:
        # an octree snapshot: its region is a volume, which these descriptors do not cover
        raise ValueError("a 3D snapshot has no region in the plane")
    if "phi" in arrays:
        return _phase_field_region(*(np.asarray(arrays[k], dtype=float)
                                     for k in ("x", "y", "h", "phi")), box)
    polygon = shapely.Polygon(np.asarray(arrays["X"], dtype=float)).buffer(0)
    return [g for g in getattr(polygon, "geoms", [polygon]) if not g.is_empty]


def region(run, snapshot):
    """The region of ``snapshot`` of the :class:`~phasetumour.core.runfile.RunFile`
    ``run`` (its solver says what square it computed on)."""
    return snapshot_region(snapshot.arrays, get(run.solver).domain_of(run.scenario))
