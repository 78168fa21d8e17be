"""Masks grown across the faces of a tree's stencil, and each leaf's face neighbours of
its own level."""

import numpy as np

from ..core.jit import jit, unsigned


@jit
def dilate(indptr, indices, mask, out):
    """``out``: ``mask`` and every cell sharing a face with it. The stencil is
    symmetric, so each masked cell marks its neighbours: the rows of the unmasked cells,
    most of a grid, are never read."""
    for i in range(indptr.size - 1):
        out[i] = mask[i]
    for i in range(indptr.size - 1):
        if mask[i]:
            for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                out[unsigned(indices[k])] = True


def with_neighbours(stencil, mask, layers=1):
    """``mask`` and every cell at most ``layers`` faces away from it."""
    out = np.array(mask, dtype=np.bool_)  # a new array even for no layers
    for _ in range(layers):
        grown = np.empty(out.size, dtype=np.bool_)
        dilate(stencil.indptr, stencil.indices, out, grown)
        out = grown
    return out


@jit
def _face_table(indptr, indices, level, position, out):
    dim = len(position)
    for c in range(level.size):
        for k in range(unsigned(indptr[c]), unsigned(indptr[c + 1])):
            n = indices[k]
            if n == c or level[n] != level[c]:
                continue
            axis, side = -1, 0
            for a in range(dim):
                step = position[a][n] - position[a][c]
                if step != 0:
                    if axis >= 0 or (step != 1 and step != -1):
                        axis = -2  # an edge or corner neighbour: not a face
                        break
                    axis, side = a, (step + 1) // 2
            if axis >= 0:
                out[c, 2 * axis + side] = n


def face_table(stencil, level, position):
    """Per leaf, the leaves of its own level across each face, in the order -x, +x, -y,
    +y (, -z, +z); -1 where there is none (a coarser or finer leaf, or the box). From one
    pass over the stencil rows (``position``: the tuple of integer positions)."""
    out = np.full((level.size, 2 * len(position)), -1, dtype=np.int64)
    _face_table(stencil.indptr, stencil.indices, np.ascontiguousarray(level, dtype=np.int64),
                tuple(np.ascontiguousarray(p, dtype=np.int64) for p in position), out)
    return out
