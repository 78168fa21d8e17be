"""Conservative transfer of cell averages between two trees on the same box.

Each leaf covers a contiguous range of finest-level Morton keys, so both grids are
partitions of one key interval. Cutting it at the union of their breakpoints gives the
overlaps; the new average is the overlap-weighted mean of the old ones. Refining
copies, coarsening averages, and the integral of every field is preserved exactly.
"""

import numpy as np

from ..core.jit import jit, unsigned


@jit
def _overlaps(old, new, total, length, src, dst, norm):
    """Merge the sorted keys ``old`` and ``new`` (both from 0): per overlap its
    ``length`` in finest cells, its old leaf ``src`` and new leaf ``dst``, and per new
    leaf the sum of its overlaps' lengths in their order; the number of overlaps."""
    i, j, m, start = 0, 0, 0, 0
    while i < old.size or j < new.size:
        if j == new.size or (i < old.size and old[unsigned(i)] < new[unsigned(j)]):
            cut = old[unsigned(i)]
        else:
            cut = new[unsigned(j)]
        if i < old.size and old[unsigned(i)] == cut:
            i += 1
        if j < new.size and new[unsigned(j)] == cut:
            j += 1
        if m > 0:
            length[unsigned(m - 1)] = cut - start
        start = cut
        src[unsigned(m)] = i - 1  # the last leaf starting at or before the cut
        dst[unsigned(m)] = j - 1
        m += 1
    if m > 0:
        length[unsigned(m - 1)] = total - start
    for k in range(m):
        norm[unsigned(dst[k])] += length[k]
    return m


class Transfer:
    """Precomputed overlap map from ``old`` leaves to ``new`` leaves.

    The overlaps come from one merge of the two key arrays (a kernel; the numpy
    version by a sorted union and two searches is the reference of
    ``tests/test_grid.py``), the same arrays to the bit.
    """

    def __init__(self, old, new):
        if old.max_level != new.max_level or old.box != new.box:
            raise ValueError("transfer needs two grids on the same box and finest level")
        total = 1 << (old.dim * old.max_level)  # finest cells in the box
        most = old.n_cells + new.n_cells
        length = np.empty(most)
        src, dst = np.empty(most, dtype=np.int64), np.empty(most, dtype=np.int64)
        self.n_new = new.n_cells
        self.norm = np.zeros(self.n_new)
        m = _overlaps(np.ascontiguousarray(old.morton, dtype=np.int64),
                      np.ascontiguousarray(new.morton, dtype=np.int64), total, length,
                      src, dst, self.norm)
        self.length, self.src, self.dst = length[:m].copy(), src[:m].copy(), dst[:m].copy()

    def __call__(self, values):
        """Cell averages on the new grid of ``values`` given on the old one."""
        moved = np.bincount(self.dst, weights=self.length * values[self.src],
                            minlength=self.n_new)
        return moved / self.norm
