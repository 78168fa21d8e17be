r"""The zero level set of :math:`\varphi` on a quadtree, and its total curvature.

Every cell of the diffuse interface is a finest cell, so the band maps onto a patch of
the uniform finest lattice; cells of the patch outside the band take the value of the
leaf that covers them (there :math:`\varphi = \pm 1`). contourpy traces the zero contour
of that patch.
"""

import contourpy
import numpy as np

from ..core.errors import SimulationError
from ..grid.morton import morton_key


def _patch(grid, phi):
    band = np.abs(phi) < 1.0
    if not band.any():
        return None
    level = grid.max_level
    if np.any(grid.level[band] != level):
        raise SimulationError("the diffuse interface has left the finest cells")
    n = 1 << level
    i0, i1 = max(grid.i[band].min() - 2, 0), min(grid.i[band].max() + 3, n)
    j0, j1 = max(grid.j[band].min() - 2, 0), min(grid.j[band].max() + 3, n)
    ii, jj = np.meshgrid(np.arange(i0, i1), np.arange(j0, j1))
    leaf = np.searchsorted(grid.morton, morton_key(ii, jj), side="right") - 1
    h = 2.0 * grid.box / n
    x = -grid.box + (np.arange(i0, i1) + 0.5) * h
    y = -grid.box + (np.arange(j0, j1) + 0.5) * h
    return x, y, phi[leaf]


def _sample(x, y, z, point):
    """Value of the patch cell nearest to ``point``."""
    h = x[1] - x[0]
    ix = int(np.clip(np.rint((point[0] - x[0]) / h), 0, len(x) - 1))
    iy = int(np.clip(np.rint((point[1] - y[0]) / h), 0, len(y) - 1))
    return z[iy, ix]


def zero_contours(grid, phi):
    """Lines of :math:`\\varphi = 0` as a list of (n, 2) arrays (closed lines repeat their
    first point)."""
    patch = _patch(grid, phi)
    if patch is None:
        return []
    x, y, z = patch
    return list(contourpy.contour_generator(x, y, z).lines(0.0))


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
