r"""The zero level surface of :math:`\varphi` on an octree, and what it encloses.

Every cell of the diffuse interface is a finest cell, so, as the 2D zero contour
(:mod:`phasetumour.grid.raster`), the surface :math:`\varphi = 0` is traced on the finest
lattice inside the window around the band, where the coarser leaves hold
:math:`\varphi = \pm 1`: scikit-image's marching cubes on
:func:`phasetumour.grid.raster3d.finest_raster_3d`, with the lattice spacing and the
window's origin, so that vertices are in the coordinates of the box. Its triangles are
oriented with normals towards decreasing :math:`\varphi`, out of the tissue.
"""

from dataclasses import dataclass

import numpy as np
from skimage.measure import marching_cubes

from .raster3d import band_window_3d, finest_raster_3d, window_origin

__all__ = ["Surface", "zero_surface", "enclosed_volume", "surface_area"]


@dataclass
class Surface:
    """A triangulated surface: ``vertices`` (n, 3) in box coordinates, ``triangles``
    (m, 3) vertex indices wound with their normals out of the tissue, and ``normals``
    (n, 3), the unit normals at the vertices from the gradient of the traced field
    (smooth where the triangles' own normals follow the lattice: for shading)."""

    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray

    @property
    def empty(self):
        return len(self.triangles) == 0


def zero_surface(x, y, z, h, phi, box, step_size=1):
    """The surface :math:`\\varphi = 0` of an octree snapshot.

    Parameters
    ----------
    x, y, z, h, phi : array_like
        The leaves' centres, sizes and phase field.
    box : float
        Half-width of the box the leaves tile.
    step_size : int, optional
        Marching cubes' step in finest cells: 1 traces every finest cell; larger steps
        give a coarser surface with about ``1/step_size**2`` the triangles (for drawing).

    Returns
    -------
    Surface
        Empty when :math:`\\varphi` has no band or does not change sign.
    """
    h = np.asarray(h, dtype=float)
    window = band_window_3d(x, y, z, h, phi, box)
    nothing = Surface(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3)))
    if window is None:
        return nothing
    raster = finest_raster_3d(x, y, z, h, phi, box, window)
    if not (np.nanmin(raster) < 0.0 < np.nanmax(raster)):
        return nothing
    fine = float(h.min())
    # its vertex normals point down the gradient ("descent"), out of the tissue
    vertices, triangles, normals, _ = marching_cubes(raster, level=0.0, spacing=(fine,) * 3,
                                               step_size=int(step_size),
                                               allow_degenerate=False)
    # marching cubes winds its triangles (right-hand rule) towards higher values, into
    # the tissue (the enclosed volume of a sphere came out negative): reversed, out
    return Surface(vertices + np.array(window_origin(window, fine, box)),
                   np.ascontiguousarray(triangles[:, ::-1], dtype=np.int64),
                   normals.astype(float))


def _corners(surface):
    v, t = surface.vertices, surface.triangles
    return v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]


def enclosed_volume(surface):
    r"""Volume enclosed by a closed oriented surface, by the divergence theorem:
    :math:`\frac13\oint x\cdot\nu\,dA = \frac16\sum_T a\cdot(b\times c)` over the
    triangles :math:`T = (a, b, c)`."""
    if surface.empty:
        return 0.0
    a, b, c = _corners(surface)
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def surface_area(surface):
    """Sum of the triangles' areas."""
    if surface.empty:
        return 0.0
    a, b, c = _corners(surface)
    return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
