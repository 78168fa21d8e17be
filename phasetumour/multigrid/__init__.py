"""Geometric multigrid on the quadtree, driven from Python, run in compiled kernels.

:class:`Multigrid` holds the hierarchy of one grid (:mod:`.hierarchy`), the values of
every level in one array and the work space of the cycle; :func:`as_pyamg` hands the
same levels to pyamg, whose own V-cycle is the reference the compiled one is tested
against.
"""

import numpy as np

from . import kernels
from .hierarchy import TreeHierarchy, build_hierarchy
from .reference import as_pyamg

__all__ = ["Multigrid", "TreeHierarchy", "as_pyamg", "build_hierarchy"]

# Over-correction of the coarse-grid step (kernels.vcycle). Measured on the merging
# settings at t = 0.6 (22.6k cells, PCG from zero to 1e-6): 18 iterations at 1.0,
# 16 at 1.5, 18 at 1.8, 20 at 1.9.
OMEGA = 1.5


class Multigrid:
    """The tree multigrid of one quadtree; level 0's values are :attr:`fine_data`."""

    def __init__(self, grid, max_coarse=64, omega=OMEGA):
        self.hierarchy = h = build_hierarchy(grid, max_coarse)
        self.omega = float(omega)
        self.data = np.zeros(h.nnz_offset[-1])
        self.active = np.zeros(h.cell_offset[-1], dtype=np.int8)
        self._xs = np.zeros(h.cell_offset[-1])
        self._bs = np.zeros(h.cell_offset[-1])
        self.inverse = np.ones(h.cell_offset[-1])
        self.coarse_inverse = None

    @property
    def fine_data(self):
        """Stored values of the fine matrix (a view: assemble into it)."""
        return self.data[:self.hierarchy.nnz_offset[1]]

    @property
    def pattern(self):
        h = self.hierarchy
        return (h.sizes, h.cell_offset, h.nnz_offset, h.indptr, h.indices, h.aggregate)

    def refresh(self):
        """Active cells and coarse operators from the fine values."""
        h = self.hierarchy
        kernels.galerkin(*self.pattern, h.entry_map, self.data, self.active)
        kernels.inverse_diagonal(h.sizes, h.cell_offset, h.nnz_offset, h.indptr, h.indices,
                                 self.data, self.inverse)
        self.coarse_inverse = kernels.coarse_inverse(h.sizes, h.cell_offset, h.nnz_offset,
                                                     h.indptr, h.indices, self.data)

    def vcycle(self, b):
        """One V-cycle from zero on ``b`` (the preconditioner), as a new array."""
        n = self.hierarchy.sizes[0]
        self._bs[:n] = b
        kernels.vcycle(*self.pattern, self.hierarchy.order, self.hierarchy.last_colour,
                       self.inverse, self.data,
                       self.active,
                       self.coarse_inverse,
                       self.omega, self._xs, self._bs)
        return self._xs[:n].copy()

    def cg(self, rhs, u, rtol, rtol0, maxiter):
        """Preconditioned CG in place on ``u``; see :func:`kernels.pcg`."""
        return kernels.pcg(*self.pattern, self.hierarchy.order, self.hierarchy.last_colour,
                           self.inverse, self.data,
                           self.active,
                           self.coarse_inverse, self.omega, rhs, u, rtol, rtol0, maxiter, self._xs, self._bs)
