r"""Components and holes of the tissue :math:`\{\varphi > 0\}`, counted on the band.

The total curvature of a closed curve is fixed by its topology,
:math:`\oint_\Gamma\kappa\,ds = -2\pi\chi` with :math:`\chi` = components - holes of the
tissue (:math:`\kappa = -1/R` on a circle). :math:`\chi` is a sum over the 2x2 blocks of
the finest lattice (Gray's local formula for 4-connected pixels),

.. math::
    \chi = \tfrac14\left(n_1 - n_3 + 2 n_d\right),

with :math:`n_1, n_3` the blocks holding one or three tissue pixels and :math:`n_d` the
blocks holding two diagonal ones. Only blocks that hold both signs count, and they lie
where :math:`\varphi` changes sign, on the finest cells of the band, so the sum costs a
pass over the finest cells instead of a raster of the band's bounding box
(:func:`phasetumour.diffuse.contour.total_curvature` traces the contour and is the reference).
"""

import numpy as np

from ..core.errors import SimulationError
from ..core.jit import jit, unsigned


@jit
def _neighbour(indptr, indices, level, i, j, c, di, dj):
    """The leaf of the same level at (i + di, j + dj) next to leaf ``c``, or -1."""
    for k in range(indptr[c], indptr[c + 1]):
        n = indices[k]
        if level[n] == level[c] and i[n] == i[c] + di and j[n] == j[c] + dj:
            return n
    return -1


@jit
def _block(indptr, indices, level, i, j, phi, c):
    """Gray's count of the block anchored at leaf ``c`` (its lower-left pixel), or
    -1 << 40 if the block reaches a coarser leaf."""
    e = _neighbour(indptr, indices, level, i, j, c, 1, 0)
    n = _neighbour(indptr, indices, level, i, j, c, 0, 1)
    ne = _neighbour(indptr, indices, level, i, j, e, 0, 1) if e >= 0 else -1
    if e < 0 or n < 0 or ne < 0:
        return -(1 << 40)
    a, b, d, f = phi[c] > 0.0, phi[e] > 0.0, phi[n] > 0.0, phi[ne] > 0.0
    count = int(a) + int(b) + int(d) + int(f)
    if count == 1:
        return 1
    if count == 3:
        return -1
    if count == 2 and a == f:
        return 2
    return 0


@jit
def euler_blocks(indptr, indices, level, i, j, phi, finest):
    """Gray's sum :math:`n_1 - n_3 + 2n_d` over the mixed 2x2 blocks of the finest
    lattice; -1 << 40 if a mixed block reaches a coarser leaf.

    A mixed block has two face neighbours of opposite signs, so one of its pixels has a
    face neighbour of the other sign: the blocks visited are the four around each such
    pixel, each once.
    """
    n_cells = level.size
    visited = np.zeros(n_cells, dtype=np.bool_)
    total = 0
    for c in range(n_cells):
        sign = phi[c] > 0.0
        edge = False
        for k in range(unsigned(indptr[c]), unsigned(indptr[c + 1])):
            if (phi[unsigned(indices[k])] > 0.0) != sign:
                edge = True
                break
        if not edge:
            continue
        if level[c] != finest:
            return -(1 << 40)
        w = _neighbour(indptr, indices, level, i, j, c, -1, 0)
        s = _neighbour(indptr, indices, level, i, j, c, 0, -1)
        sw = _neighbour(indptr, indices, level, i, j, w, 0, -1) if w >= 0 else -1
        for anchor in (c, w, s, sw):
            if anchor < 0:
                # a coarser leaf (or the edge of the box) next to a change of sign
                return -(1 << 40)
            if visited[anchor]:
                continue
            visited[anchor] = True
            count = _block(indptr, indices, level, i, j, phi, anchor)
            if count == -(1 << 40):
                return count
            total += count
    return total


def euler_characteristic(grid, phi):
    """Components minus holes of :math:`\\{\\varphi > 0\\}` (4-connected on the finest
    lattice, so a diagonal contact neither joins two components nor closes a hole)."""
    total = euler_blocks(grid.stencil.indptr, grid.stencil.indices, grid.level, grid.i,
                         grid.j, np.ascontiguousarray(phi, dtype=np.float64), grid.max_level)
    if total == -(1 << 40):
        raise SimulationError("the diffuse interface has left the finest cells")
    if total % 4:
        raise AssertionError(f"Gray's block sum {total} is not a multiple of 4")
    return total // 4


def total_curvature(grid, phi):
    r""":math:`\oint_\Gamma\kappa\,ds = -2\pi\chi` of the zero level set."""
    return -2.0 * np.pi * euler_characteristic(grid, phi)
