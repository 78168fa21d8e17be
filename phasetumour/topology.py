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
(:func:`phasetumour.contour.total_curvature` traces the contour and is the reference).
"""

import numpy as np

from .errors import SimulationError
from .jit import jit


@jit
def _neighbour(indptr, indices, level, i, j, c, di, dj):
    """The leaf of the same level at (i + di, j + dj) next to leaf ``c``, or -1."""
    for k in range(indptr[c], indptr[c + 1]):
        n = indices[k]
        if level[n] == level[c] and i[n] == i[c] + di and j[n] == j[c] + dj:
            return n
    return -1


@jit
def euler_blocks(indptr, indices, level, i, j, phi, finest):
    """Gray's sum :math:`n_1 - n_3 + 2n_d` over the mixed 2x2 blocks anchored at the
    finest leaves; -1 << 40 if a mixed block reaches a coarser leaf."""
    total = 0
    for c in range(level.size):
        if level[c] != finest:
            continue
        e = _neighbour(indptr, indices, level, i, j, c, 1, 0)
        nn = _neighbour(indptr, indices, level, i, j, c, 0, 1)
        ne = _neighbour(indptr, indices, level, i, j, e, 0, 1) if e >= 0 else -1
        a = phi[c] > 0.0
        if e < 0 or nn < 0 or ne < 0:
            # a block over a coarser leaf: it must not hold the interface
            for k in range(indptr[c], indptr[c + 1]):
                if (phi[indices[k]] > 0.0) != a:
                    return -(1 << 40)
            continue
        b, d, f = phi[e] > 0.0, phi[nn] > 0.0, phi[ne] > 0.0
        count = int(a) + int(b) + int(d) + int(f)
        if count == 1:
            total += 1
        elif count == 3:
            total -= 1
        elif count == 2 and a == f:
            total += 2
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
