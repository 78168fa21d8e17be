r"""The zero level set of :math:`\varphi` on a quadtree, and its total curvature.

The contour is traced by :func:`phasetumour.grid.raster.zero_level_set`, on the window
of the finest lattice around the band. The total curvature from its turning is the
reference of :mod:`.topology`, which the stepper uses.
"""

import contourpy
import numpy as np

from ..core.errors import SimulationError
from ..grid.raster import band_window, finest_raster, zero_level_set


def _check_finest(grid, phi):
    if np.any(grid.level[np.abs(phi) < 1.0] != grid.max_level):
        raise SimulationError("the diffuse interface has left the finest cells")


def _patch(grid, phi):
    """The band's window of the finest lattice as ``(x, y, z)``, or ``None``."""
    _check_finest(grid, phi)
    window = band_window(grid.x, grid.y, grid.h, phi, grid.box)
    return None if window is None else finest_raster(grid.x, grid.y, grid.h, phi, grid.box,
                                                     window)


def _sample(x, y, z, point):
    """Value of the patch cell nearest to ``point``."""
    h = x[1] - x[0]
    ix = int(np.clip(np.rint((point[0] - x[0]) / h), 0, len(x) - 1))
    iy = int(np.clip(np.rint((point[1] - y[0]) / h), 0, len(y) - 1))
    return z[iy, ix]


def zero_contours(grid, phi):
    """Lines of :math:`\\varphi = 0` as a list of (n, 2) arrays (closed lines repeat their
    first point)."""
    _check_finest(grid, phi)
    return zero_level_set(grid.x, grid.y, grid.h, phi, grid.box)


def total_curvature(grid, phi):
    r""":math:`\oint_\Gamma \kappa\,ds` over the zero contour, from its total turning.

    With the tissue on the left of a closed line, :math:`\oint\kappa\,ds` is minus the
    turning of the line (:math:`\kappa = -1/R` on a circle), so each outer boundary adds
    :math:`-2\pi` and each hole :math:`+2\pi`.
    """
    patch = _patch(grid, phi)
    if patch is None:
        return 0.0
    x, y, z = patch
    total = 0.0
    for line in contourpy.contour_generator(x, y, z).lines(0.0):
        if len(line) < 4 or not np.allclose(line[0], line[-1]):
            continue
        edges = np.diff(line, axis=0)
        edges = edges[np.hypot(edges[:, 0], edges[:, 1]) > 0]
        angles = np.arctan2(edges[:, 1], edges[:, 0])
        turns = np.diff(np.append(angles, angles[0]))
        turning = np.sum((turns + np.pi) % (2 * np.pi) - np.pi)
        # phi grows into the tissue: compare it on both sides of the longest edge.
        k = np.argmax(np.hypot(edges[:, 0], edges[:, 1]))
        mid = line[k] + 0.5 * edges[k]
        normal = np.array([-edges[k, 1], edges[k, 0]]) / np.hypot(*edges[k])
        offset = 1.5 * (x[1] - x[0]) * normal
        tissue_left = _sample(x, y, z, mid + offset) > _sample(x, y, z, mid - offset)
        total += -turning if tissue_left else turning
    return float(total)
