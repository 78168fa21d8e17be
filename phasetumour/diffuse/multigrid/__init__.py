"""Geometric multigrid on the quadtree, driven from Python, run in compiled kernels.

:class:`Multigrid` holds the hierarchy of one grid (:mod:`.hierarchy`), the values of
every level in one array and the work space of the cycle; :func:`as_pyamg` hands the
same levels to pyamg, whose own V-cycle is the reference the compiled one is tested
against.
"""

import numpy as np

from ...core.errors import SimulationError
from . import kernels, krylov
from .hierarchy import TreeHierarchy, build_hierarchy
from .reference import as_pyamg

__all__ = ["Multigrid", "TreeHierarchy", "as_pyamg", "build_hierarchy"]

# The coarse operators' flux part, scaled (kernels.galerkin). Piecewise-constant
# interpolation makes the Galerkin flux twice as stiff as the finite volumes of the
# coarser tree (a coarse face sums the transmissibilities of the fine faces it covers,
# but its centres are twice as far apart), in 2D and 3D, while the Robin reaction sums
# right. Scaling the flux by s instead of the whole correction by an over-correction
# omega (the earlier cycle: s = 1, omega = 1.2) cuts CG's iterations from zero to 1e-8
# (measured on one state of each, s = 1 and omega = 1.2 / s = 0.55, 0.6, 0.65, 0.7 with
# omega = 1): radial-a0.1-b0.1-consistent (83k cells) 23 / 16, 16, 16, 17; merging at
# t = 0.6 (22.7k cells) 22 / 14, 14, 14, 15; oblate-spheroid-3d 18 / 14, 14, 14, 15;
# radial-a1-b0.1 22 / 12, 13, 14, 16. Omega = 0.9 or 1.1 with s = 0.6 was no better on
# any of the four (the same, or one or two iterations more). docs/design.md §5.1.
FLUX_SCALE = 0.6
OMEGA = 1.0


class Multigrid:
    """The tree multigrid of one quadtree.

    Its levels are numbered colour by colour (:mod:`.hierarchy`). The finest level is
    filled either in place, through :meth:`level0` (the pressure solver's assembly),
    then :meth:`refresh_coarse`, or by :meth:`refresh` from the fine matrix in the grid's
    own CSR order; :meth:`vcycle` and :meth:`cg` take and give vectors in the grid's
    order.
    """

    def __init__(self, grid, max_coarse=64, omega=OMEGA, flux_scale=FLUX_SCALE):
        self.hierarchy = h = build_hierarchy(grid, max_coarse)
        self.omega, self.flux_scale = float(omega), float(flux_scale)
        self.data = np.zeros(h.nnz_offset[-1])
        self.active = np.zeros(h.cell_offset[-1], dtype=np.int8)
        self._xs = np.zeros(h.cell_offset[-1])
        self._bs = np.zeros(h.cell_offset[-1])
        # the cycle's and CG's vectors over level 0, kept so a solve allocates nothing
        self._rs, self._v = np.empty(h.sizes[0]), np.empty(h.sizes[0])
        self._r, self._p, self._q = (np.empty(h.sizes[0]) for _ in range(3))
        self._tissue = np.zeros(h.sizes[0], dtype=np.bool_)
        self.inverse = np.ones(h.cell_offset[-1])
        self.coarse_inverse = None

    @property
    def pattern(self):
        h = self.hierarchy
        return (h.sizes, h.cell_offset, h.nnz_offset, h.indptr, h.indices, h.aggregate)

    def level0(self):
        """Views of level 0 for an assembly that fills it in place: the stored values,
        the activity flags and the reciprocal diagonal (each row's order:
        ``hierarchy.level0_row`` and ``level0_entry``); then :meth:`refresh_coarse`."""
        h = self.hierarchy
        n = h.sizes[0]
        return self.data[:h.nnz_offset[1]], self.active[:n], self.inverse[:n]

    def refresh(self, fine_values, coarse=True):
        """Level 0 from the stored values of the fine matrix (in the CSR order of the
        grid's stencil), then :meth:`refresh_coarse`."""
        h = self.hierarchy
        n = h.sizes[0]
        kernels.gather(fine_values, h.entry_permutation, self.data[:h.nnz_offset[1]])
        kernels.mark_active(h.indptr, h.indices, self.data, self.active, n)
        kernels.inverse_diagonal(h.diagonal, self.data, self.inverse, 0, n)
        self.refresh_coarse(coarse)

    def refresh_coarse(self, coarse=True):
        """With ``coarse``, the coarse operators from level 0 as it stands.

        Coarse operators of an earlier fine matrix still make a symmetric positive
        definite V-cycle: CG converges, in as many more iterations as the operators lag.
        """
        h = self.hierarchy
        if not (coarse or self.coarse_inverse is None):  # else nothing to lag behind yet
            return
        kernels.galerkin(h.sizes, h.cell_offset, h.nnz_offset, h.indptr, h.indices,
                         h.child_ptr, h.children, h.entry_map, h.diagonal, self.data,
                         self.active, self.flux_scale)
        kernels.inverse_diagonal(h.diagonal, self.data, self.inverse, h.sizes[0],
                                 h.cell_offset[-1])
        try:
            self.coarse_inverse = kernels.coarse_inverse(h.sizes, h.cell_offset,
                                                         h.nnz_offset, h.indptr, h.indices,
                                                         self.data)
        except np.linalg.LinAlgError:
            # part of the tissue without any diffuse interface: a pure Neumann problem
            raise SimulationError("the pressure problem is singular: part of the tissue "
                                  "has no diffuse interface (|phi| < 1)") from None

    @property
    def _cycle(self):
        """The arrays every cycle takes, in the kernels' order."""
        h = self.hierarchy
        return (*self.pattern, h.colour_ptr, h.colour_start, self.inverse, self.data,
                self.active, self.coarse_inverse, self.omega)

    def vcycle(self, b):
        """One V-cycle from zero on ``b`` (the preconditioner), as a new array."""
        h = self.hierarchy
        n = h.sizes[0]
        self._bs[:n] = b[h.permutation]
        kernels.vcycle(*self._cycle, self._xs, self._bs, self._rs)
        x = np.empty(n)
        x[h.permutation] = self._xs[:n]
        return x

    def cg(self, rhs, u, rtol, rtol0, maxiter, tissue=None, level0_rhs=False):
        """Preconditioned CG in place on ``u`` (in the grid's order); see
        :func:`krylov.pcg`. ``rhs`` is in the grid's order, or in level 0's with
        ``level0_rhs``; ``tissue`` is a boolean mask in the grid's order (or none) of
        the cells whose common offset the solve corrects at its end."""
        perm = self.hierarchy.permutation
        v = self._v
        kernels.gather(u, perm, v)
        if level0_rhs:
            b = rhs
        else:
            b = np.empty(perm.size)
            kernels.gather(rhs, perm, b)
        flags = self._tissue
        if tissue is None:
            flags[:] = False
        else:
            kernels.gather(np.asarray(tissue, dtype=np.bool_), perm, flags)
        result = krylov.pcg(*self._cycle, b, v, rtol, rtol0, maxiter, flags, self._xs,
                            self._bs, self._rs, self._r, self._p, self._q)
        kernels.scatter(v, perm, u)
        return result
