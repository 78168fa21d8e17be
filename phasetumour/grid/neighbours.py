"""Masks grown across the faces of a tree's stencil."""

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
