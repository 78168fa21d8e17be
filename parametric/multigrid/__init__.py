r"""Geometric multigrid on the box of the cut-cell grid, for the bulk solve of
:mod:`parametric.bulk`.

The cut-cell matrix lives on the box of ``geometry.shape`` cells, cells outside the
polygon decoupled (identity rows). Each coarser level coarsens the box by three along
each axis: coarse cell :math:`I` covers fine cells :math:`3(I-1)` to :math:`3(I-1)+2`, so
its centre is that of fine cell :math:`3(I-1)+1` and every level keeps a ring of
inactive cells along its edges (:math:`n \mapsto \lfloor (n-2)/3 \rfloor + 4` cells). The
interpolation is the tensor product of the linear one along each axis,

.. math::
    (P u)_{3I-2} = u_I, \qquad
    (P u)_{3I-3} = \tfrac23 u_I + \tfrac13 u_{I-1}, \qquad
    (P u)_{3I-1} = \tfrac23 u_I + \tfrac13 u_{I+1},

with zero rows on the decoupled cells, and the coarse operators are the Galerkin products
:math:`A_{\ell+1} = P^T A_\ell P`, nine-point stencils on every level. A box of at most
``max_coarse`` (25) cells is pseudo-inverted densely: a Galerkin product can be
singular, where a thin part of the polygon leaves more active coarse cells than fine
ones to tell them apart; Gauss-Seidel smooths such a level as well as any other.
Nothing depends on the polygon but the values, so the levels are computed afresh for
every solve and the grid may move with the polygon.

Measured (CG preconditioned by one V(1,1)-cycle, forward then backward lexicographic
Gauss-Seidel, to a relative residual of :math:`10^{-10}` on the Jacobi-scaled system;
disc, ellipse and star from 700 to 46k cells, :math:`\alpha` = 0.1 to 1): 12
iterations throughout, against 9-15 for a Ruge-Stuben hierarchy and 17-52, growing like
:math:`1/h`, for the piecewise-constant aggregation of :mod:`phasetumour.diffuse.multigrid`.
Coarsening by two with bilinear interpolation needs 8-9 iterations, but its Galerkin
operators have 21-25 points, which made the products three times and the cycles twice
as dear. Two sweeps a side (V(2,2)) need 8-9 iterations for about the same work.

The compiled kernels are in :mod:`.levels` and :mod:`.cycle`; :func:`as_pyamg` gives
pyamg the same levels, and its V-cycle is the reference of the compiled one.
"""

import numpy as np
import scipy.sparse as sp
from pyamg.multilevel import MultilevelSolver
from pyamg.relaxation.smoothing import change_smoothers

from . import cycle, levels

__all__ = ["BoxMultigrid", "as_pyamg", "coarse_size", "interpolation"]

def coarse_size(n):
    """Cells along one axis of the level below a box of ``n`` cells."""
    return (n - 2) // 3 + 4


def interpolation(n):
    r"""The one-dimensional interpolation from :func:`coarse_size` cells to ``n``.

    Returns
    -------
    index : ndarray of int64, shape (n, 2)
        The two coarse cells of each fine cell (the second repeats the first where it
        has weight zero).
    weight : ndarray, shape (n, 2)
        Their weights, summing to one.
    """
    i = np.arange(n)
    own, rem = i // 3 + 1, i % 3
    other = np.where(rem == 0, own - 1, np.where(rem == 2, own + 1, own))
    weight = np.where(rem[:, None] == 1, [1.0, 0.0], [2.0 / 3.0, 1.0 / 3.0])
    return np.column_stack([own, other]).astype(np.int64), weight


class BoxMultigrid:
    """The levels of one box of ``shape`` cells, their values and the cycle's work space.

    Parameters
    ----------
    shape : tuple of int
        ``(nx, ny)`` of level 0; its cells along the edges must stay inactive.
    max_coarse : int
        The coarsening stops at a box of at most this many cells.
    """

    def __init__(self, shape, max_coarse=25):
        shapes, tables = [tuple(int(s) for s in shape)], []
        while shapes[-1][0] * shapes[-1][1] > max_coarse:
            nx, ny = shapes[-1]
            coarse = (coarse_size(nx), coarse_size(ny))
            if coarse == (nx, ny):
                break
            tables.append((interpolation(nx), interpolation(ny)))
            shapes.append(coarse)
        self.shapes = shapes
        self.nx = np.array([s[0] for s in shapes], dtype=np.int64)
        self.ny = np.array([s[1] for s in shapes], dtype=np.int64)
        cells = self.nx * self.ny
        self.cell_offset = np.concatenate([[0], np.cumsum(cells)]).astype(np.int64)
        self.data_offset = 9 * self.cell_offset
        self.x_offset = np.concatenate([[0], np.cumsum(self.nx[:-1])]).astype(np.int64)
        self.y_offset = np.concatenate([[0], np.cumsum(self.ny[:-1])]).astype(np.int64)
        self.row_offset = np.concatenate([[0], np.cumsum(self.nx)]).astype(np.int64)
        self._lo = np.zeros(self.row_offset[-1], dtype=np.int64)
        self._hi = np.zeros(self.row_offset[-1], dtype=np.int64)

        def flat(arrays, dtype):
            arrays = list(arrays) or [np.zeros((1, 2))]
            return np.ascontiguousarray(np.concatenate(arrays).ravel(), dtype=dtype)

        self.ix = flat((t[0][0] for t in tables), np.int64)
        self.wx = flat((t[0][1] for t in tables), float)
        self.iy = flat((t[1][0] for t in tables), np.int64)
        self.wy = flat((t[1][1] for t in tables), float)
        half = max(self.nx[:-1] * self.ny[1:], default=1)
        self._half = np.zeros(9 * half)
        self._half_active = np.zeros(half, dtype=np.int8)
        self.data = np.zeros(self.data_offset[-1])
        self.active = np.zeros(self.cell_offset[-1], dtype=np.int8)
        self._xs = np.zeros(self.cell_offset[-1])
        self._bs = np.zeros(self.cell_offset[-1])
        self._work = np.zeros(max(half, self.ny[0]))
        self.inverse = np.ones(self.cell_offset[-1])
        self.coarse_inverse = None

    @property
    def n_levels(self):
        return len(self.shapes)

    @property
    def fine_data(self):
        """Level 0's values as a ``(cells, 9)`` view: assemble into it."""
        return self.data[:self.data_offset[1]].reshape(-1, 9)

    @property
    def fine_active(self):
        """Level 0's active flags (a view): set them with the values."""
        return self.active[:self.cell_offset[1]]

    @property
    def _levels(self):
        return (self.nx, self.ny, self.cell_offset, self.data_offset, self.x_offset,
                self.ix, self.wx, self.y_offset, self.iy, self.wy)

    @property
    def _cycle(self):
        """The arrays every cycle takes, in the kernels' order."""
        return (*self._levels, self.row_offset, self._lo, self._hi, self.data, self.active,
                self.inverse, self.coarse_inverse)

    def refresh(self):
        """Coarse levels, active cells and the coarsest inverse from level 0."""
        levels.galerkin(*self._levels, self.data, self.active, self._half,
                         self._half_active)
        levels.prepare(self.nx, self.ny, self.cell_offset, self.row_offset, self.data,
                        self.active, self.inverse, self._lo, self._hi)
        self.coarse_inverse = levels.coarse_inverse(self.nx, self.ny, self.cell_offset,
                                                     self.data_offset, self.data,
                                                     self.active)

    def vcycle(self, b):
        """One V-cycle from zero on ``b`` (the preconditioner), as a new array."""
        n = self.cell_offset[1]
        self._bs[:n] = b
        cycle.vcycle(*self._cycle, self._xs, self._bs, self._work,
                       np.zeros(self.ny[0] + 8))
        return self._xs[:n].copy()

    def cg(self, rhs, u, rtol, maxiter):
        """Preconditioned CG in place on ``u``; see :func:`parametric.multigrid.cycle.pcg`."""
        return cycle.pcg(*self._cycle, rhs, u, float(rtol), int(maxiter), self._xs,
                           self._bs)

    def matrix(self, lev):
        """Level ``lev``'s matrix as a CSR matrix over its box."""
        nx, ny = self.shapes[lev]
        values = self.data[self.data_offset[lev]:self.data_offset[lev + 1]].reshape(-1, 9)
        cell, slot = np.nonzero(values)
        return sp.csr_matrix((values[cell, slot],
                              (cell, cell + (slot // 3 - 1) * ny + slot % 3 - 1)),
                             shape=(nx * ny, nx * ny))

    def prolongation(self, lev):
        """The interpolation from level ``lev + 1`` to ``lev``, zero on inactive rows."""
        (nx, ny), (mx, my) = self.shapes[lev], self.shapes[lev + 1]

        def one(index, weight, start, n, m):
            part = slice(2 * start, 2 * (start + n))
            return sp.csr_matrix((weight[part], (np.repeat(np.arange(n), 2), index[part])),
                                 shape=(n, m))

        P = sp.kron(one(self.ix, self.wx, self.x_offset[lev], nx, mx),
                    one(self.iy, self.wy, self.y_offset[lev], ny, my))
        act = self.active[self.cell_offset[lev]:self.cell_offset[lev + 1]].astype(float)
        P = (sp.diags(act) @ P).tocsr()
        P.eliminate_zeros()
        return P


def as_pyamg(multigrid):
    """A pyamg solver with the levels of ``multigrid`` (refreshed): the reference.

    Level matrices over whole boxes (identity rows on inactive cells), interpolation
    :meth:`BoxMultigrid.prolongation`, restriction its transpose, forward then backward
    Gauss-Seidel in the boxes' natural order, as the compiled cycle does.
    """
    levels = []
    for lev in range(multigrid.n_levels):
        level = MultilevelSolver.Level()
        level.A = multigrid.matrix(lev)
        if lev < multigrid.n_levels - 1:
            level.P = multigrid.prolongation(lev)
            level.R = level.P.T.tocsr()
        levels.append(level)
    ml = MultilevelSolver(levels, coarse_solver="pinv")
    change_smoothers(ml, presmoother=("gauss_seidel", {"sweep": "forward"}),
                     postsmoother=("gauss_seidel", {"sweep": "backward"}))
    return ml
