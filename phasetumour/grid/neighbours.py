"""Masks grown across the faces of a tree's stencil."""

import numpy as np

from ..core.jit import jit, unsigned


@jit
def dilate(indptr, indices, mask, out):
    """``out``: ``mask`` and every cell sharing a face with it."""
    for i in range(indptr.size - 1):
        hit = mask[i]
        if not hit:
            for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                if mask[unsigned(indices[k])]:
                    hit = True
                    break
        out[i] = hit


def with_neighbours(stencil, mask, layers=1):
    """``mask`` and every cell at most ``layers`` faces away from it."""
    out = np.ascontiguousarray(mask, dtype=np.bool_)
    for _ in range(layers):
        grown = np.empty(out.size, dtype=np.bool_)
        dilate(stencil.indptr, stencil.indices, out, grown)
        out = grown
    return out
