"""Conservative transfer of cell averages between two trees on the same box.

Each leaf covers a contiguous range of finest-level Morton keys, so both grids are
partitions of one key interval. Cutting it at the union of their breakpoints gives the
overlaps; the new average is the overlap-weighted mean of the old ones. Refining
copies, coarsening averages, and the integral of every field is preserved exactly.
"""

import numpy as np

from .morton import sorted_union


class Transfer:
    """Precomputed overlap map from ``old`` leaves to ``new`` leaves."""

    def __init__(self, old, new):
        if old.max_level != new.max_level or old.box != new.box:
            raise ValueError("transfer needs two grids on the same box and finest level")
        total = 1 << (old.dim * old.max_level)  # finest cells in the box
        cuts = sorted_union(old.morton, new.morton)
        self.length = np.diff(np.append(cuts, total)).astype(float)
        self.src = np.searchsorted(old.morton, cuts, side="right") - 1
        self.dst = np.searchsorted(new.morton, cuts, side="right") - 1
        self.n_new = new.n_cells
        self.norm = np.bincount(self.dst, weights=self.length, minlength=self.n_new)

    def __call__(self, values):
        """Cell averages on the new grid of ``values`` given on the old one."""
        moved = np.bincount(self.dst, weights=self.length * values[self.src],
                            minlength=self.n_new)
        return moved / self.norm
