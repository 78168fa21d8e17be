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

From one step to the next the front moves by a fraction of a cell, so only the blocks
around the few pixels that changed sign change their count: :class:`EulerCount` keeps
the last sum and its tissue pixels and adds the differences of those blocks, a pass that
compares signs instead of reading the stencil (measured: 2.3 against 0.65 work units a
step at epsilon = 0.01, 3.0 against 0.5 on the merging settings).
"""

import numpy as np

from ..core.errors import SimulationError
from ..core.jit import jit, unsigned


NOT_FINEST = -(1 << 40)


@jit
def _gray(a, b, d, f):
    """Gray's count of one 2x2 block (lower left, lower right, upper left, upper right
    pixel in the tissue)."""
    count = int(a) + int(b) + int(d) + int(f)
    if count == 1:
        return 1
    if count == 3:
        return -1
    if count == 2 and a == f:
        return 2
    return 0


# The helpers below are inlined into the counts' per-cell loops: called, they made the
# full count twice as long (measured at 83k cells: 4.4-8.2 against 2.5-3.0 units).
@jit(inline="always")
def _has_lattice_neighbours(faces, c):
    # c's eight neighbours on its own level exist (its w, e, s, n and their corners)
    w, e, s, n = faces[c, 0], faces[c, 1], faces[c, 2], faces[c, 3]
    if w < 0 or e < 0 or s < 0 or n < 0:
        return False
    return faces[w, 2] >= 0 and faces[w, 3] >= 0 and faces[e, 2] >= 0 and faces[e, 3] >= 0


@jit(inline="always")
def _unresolved(level, faces, finest, c):
    # c is off the finest lattice or lacks one of its eight neighbours on it
    return level[c] != finest or not _has_lattice_neighbours(faces, c)


@jit(inline="always")
def _on_edge(indptr, indices, tissue, c):
    # c is a tissue pixel with a face neighbour outside (tissue: phi, or flags, > 0)
    if not tissue[c] > 0:
        return False
    for k in range(unsigned(indptr[c]), unsigned(indptr[c + 1])):
        if not tissue[unsigned(indices[k])] > 0:
            return True
    return False


@jit(inline="always")
def _block(faces, tissue, a):
    # Gray's count of the block whose lower-left pixel is a (its pixels exist)
    e, n = faces[a, 1], faces[a, 3]
    return _gray(tissue[a] > 0, tissue[e] > 0, tissue[n] > 0, tissue[faces[e, 3]] > 0)


@jit
def euler_blocks(indptr, indices, level, faces, phi, finest):
    """Gray's sum :math:`n_1 - n_3 + 2n_d` over the mixed 2x2 blocks of the finest
    lattice; ``NOT_FINEST`` if a tissue pixel next to the outside lacks one of its eight
    neighbours on the finest lattice (a coarser leaf there, or the box's edge).

    A mixed block holds a face between a tissue pixel and one outside, so it is one of
    the four blocks around a tissue pixel with a face neighbour outside: those are the
    blocks visited, each once. The eight neighbours of such a pixel come from three
    rows of ``faces`` (the grid's :attr:`~phasetumour.grid.tree.Tree.face_neighbours`:
    its own, its west and its east neighbour's).
    """
    visited = np.zeros(level.size, dtype=np.bool_)
    total = 0
    for c in range(level.size):
        if not _on_edge(indptr, indices, phi, c):
            continue
        if _unresolved(level, faces, finest, c):
            return NOT_FINEST
        # the blocks anchored (by their lower-left pixel) at c, w, s and sw
        w, s = faces[c, 0], faces[c, 2]
        for a in (c, w, s, faces[w, 2]):
            if not visited[a]:
                visited[a] = True
                total += _block(faces, phi, a)
    return total


@jit
def euler_update(indptr, indices, level, faces, phi, finest, tissue, seen):
    r"""The change of Gray's sum since ``tissue`` (the pixels with :math:`\varphi > 0`
    then), which becomes the pixels of ``phi``; ``NOT_FINEST`` when a pixel that changed
    sign, or a tissue pixel next to the outside around one, lacks its eight neighbours
    on the finest lattice (then ``tissue`` is left as it was). ``seen`` is work space of
    one flag per cell, all False, and left so."""
    flipped = np.empty(level.size, dtype=np.int64)  # room for every cell, one pass
    count = 0
    for c in range(level.size):
        if (phi[c] > 0.0) != tissue[c]:
            flipped[count] = c
            count += 1
    for m in range(count):
        c = flipped[m]
        if _unresolved(level, faces, finest, c):
            return NOT_FINEST
        # the pixels whose edge status may have changed: c and its face neighbours
        for q in range(-1, 4):
            p = c if q < 0 else faces[c, q]
            if _on_edge(indptr, indices, phi, p) and _unresolved(level, faces, finest, p):
                return NOT_FINEST
    # the four blocks around each flipped pixel, anchored at it and at its w, s, sw
    change = 0
    for m in range(count):
        c = flipped[m]
        w, s = faces[c, 0], faces[c, 2]
        for a in (c, w, s, faces[w, 2]):
            if not seen[a]:
                seen[a] = True
                change -= _block(faces, tissue, a)
    for m in range(count):
        tissue[flipped[m]] = not tissue[flipped[m]]
    for m in range(count):
        c = flipped[m]
        w, s = faces[c, 0], faces[c, 2]
        for a in (c, w, s, faces[w, 2]):
            if seen[a]:
                seen[a] = False
                change += _block(faces, tissue, a)
    return change


class EulerCount:
    """:func:`euler_characteristic` step after step: a full count on a new grid, then
    the change of the blocks around the pixels that changed sign (the same integer)."""

    def __init__(self):
        self._grid = None

    def __call__(self, grid, phi):
        if grid.dim != 2:
            raise ValueError("Gray's count is of a quadtree's pixels (2D)")
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        if grid is self._grid:
            change = euler_update(grid.stencil.indptr, grid.stencil.indices, grid.level,
                                  grid.face_neighbours, phi, grid.max_level, self._tissue,
                                  self._seen)
            if change != NOT_FINEST:
                self._total += change
                if self._total % 4:
                    raise AssertionError(f"Gray's block sum {self._total} is not a multiple of 4")
                return self._total // 4
        chi = euler_characteristic(grid, phi)  # raises where the update gave up
        self._grid, self._tissue = grid, phi > 0.0
        self._seen = np.zeros(grid.n_cells, dtype=np.bool_)
        self._total = 4 * chi
        return chi


def euler_characteristic(grid, phi):
    """Components minus holes of :math:`\\{\\varphi > 0\\}` (4-connected on the finest
    lattice, so a diagonal contact neither joins two components nor closes a hole)."""
    total = euler_blocks(grid.stencil.indptr, grid.stencil.indices, grid.level,
                         grid.face_neighbours, np.ascontiguousarray(phi, dtype=np.float64),
                         grid.max_level)
    if total == NOT_FINEST:
        raise SimulationError("the diffuse interface has left the finest cells")
    if total % 4:
        raise AssertionError(f"Gray's block sum {total} is not a multiple of 4")
    return total // 4


def total_curvature(grid, phi, count=euler_characteristic):
    r""":math:`\oint_\Gamma\kappa\,ds = -2\pi\chi` of the zero level set, :math:`\chi`
    by ``count`` (an :class:`EulerCount` along a run)."""
    return -2.0 * np.pi * count(grid, phi)
