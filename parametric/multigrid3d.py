r"""Geometric multigrid for the 3D cut-cell system of :mod:`parametric.bulk3d`, as a pyamg
hierarchy.

The compiled box multigrid of :mod:`parametric.multigrid` is 2D only (nine-point
stencils, two indices). Its construction carries over to 3D as sparse products: each
level coarsens the box by three along each axis (:func:`parametric.multigrid.coarse_size`),
the interpolation is the tensor product of the one-dimensional linear ones of
:func:`parametric.multigrid.interpolation` (weights :math:`1/3, 2/3, 1, 2/3, 1/3`),

.. math::
    P_{(i,j,k),(I,J,K)} = w^x_{iI}\, w^y_{jJ}\, w^z_{kK},

restricted to the rows of the active fine cells and the columns of the coarse cells they
reach (the cells outside the body are left out rather than kept as identity rows, which
changes nothing in exact arithmetic), and the coarse operators are the Galerkin products
:math:`A_{\ell+1} = P^T A_\ell P`, 27-point stencils. Smoothing is Gauss–Seidel, forward
before the coarse correction and backward after it (so the V-cycle is symmetric and CG
may use it); the coarsest level, at most ``max_coarse`` cells, is pseudo-inverted, since a
Galerkin product can be singular where a thin part of the body leaves more coarse cells
active than the fine ones can tell apart.

:func:`pcg` is the conjugate-gradient loop the solve runs with the V-cycle.

Measured iteration counts and times against pyamg's Ruge–Stüben and smoothed
aggregation are in docs/design.md §6.8.
"""

import numpy as np
import scipy.sparse as sp
from pyamg.multilevel import MultilevelSolver
from pyamg.relaxation.smoothing import change_smoothers

from .multigrid import coarse_size, interpolation

__all__ = ["prolongation", "geometric_solver", "pcg"]


def prolongation(ijk, shape):
    """Interpolation from the coarse box onto the cells ``ijk`` of a box of ``shape``.

    Returns
    -------
    P : scipy.sparse.csr_matrix, shape (len(ijk), n_coarse)
        Over the coarse cells reached only, in their box order.
    coarse_ijk : ndarray of int, shape (n_coarse, 3)
    coarse_shape : tuple of int
    """
    coarse = tuple(coarse_size(n) for n in shape)
    tables = [interpolation(n) for n in shape]
    rows, cols, vals = [], [], []
    for a in range(2):
        for b in range(2):
            for c in range(2):
                ci = tables[0][0][ijk[:, 0], a]
                cj = tables[1][0][ijk[:, 1], b]
                ck = tables[2][0][ijk[:, 2], c]
                w = (tables[0][1][ijk[:, 0], a] * tables[1][1][ijk[:, 1], b]
                     * tables[2][1][ijk[:, 2], c])
                rows.append(np.arange(ijk.shape[0]))
                cols.append((ci * coarse[1] + cj) * coarse[2] + ck)
                vals.append(w)
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    nonzero = vals > 0
    rows, cols, vals = rows[nonzero], cols[nonzero], vals[nonzero]
    reached, cols = np.unique(cols, return_inverse=True)
    P = sp.csr_matrix((vals, (rows, cols.ravel())), shape=(ijk.shape[0], reached.size))
    coarse_ijk = np.column_stack(np.unravel_index(reached, coarse))
    return P, coarse_ijk, coarse


def geometric_solver(A, ijk, shape, max_coarse=50):
    """A pyamg solver with the geometric levels of the cells ``ijk`` of a box ``shape``.

    Parameters
    ----------
    A : scipy.sparse matrix
        Symmetric positive definite, one row per cell of ``ijk``.
    ijk : ndarray of int, shape (n, 3)
        Box indices of the rows; none on the box's edge.
    shape : tuple of int
    max_coarse : int
        The coarsening stops at this many cells or fewer.
    """
    levels = []
    A = sp.csr_matrix(A)
    while True:
        level = MultilevelSolver.Level()
        level.A = A
        levels.append(level)
        if A.shape[0] <= max_coarse:
            break
        P, ijk, coarse = prolongation(ijk, shape)
        if coarse == shape or P.shape[1] >= A.shape[0]:
            break
        level.P, level.R = P, P.T.tocsr()
        A = sp.csr_matrix(level.R @ A @ P)
        shape = coarse
    ml = MultilevelSolver(levels, coarse_solver="pinv")
    change_smoothers(ml, presmoother=("gauss_seidel", {"sweep": "forward"}),
                     postsmoother=("gauss_seidel", {"sweep": "backward"}))
    return ml


def pcg(A, b, preconditioner, tol, maxiter):
    r"""Preconditioned CG from zero, stopping at :math:`\|r\| \le \mathrm{tol}\,\|b\|`.

    Returns the solution, the iterations and the relative residual reached.
    """
    x = np.zeros_like(b)
    r = b.copy()
    nb = np.linalg.norm(b)
    if nb == 0:
        return x, 0, 0.0
    z = preconditioner(r)
    p = z.copy()
    rz = r @ z
    for it in range(1, maxiter + 1):
        q = A @ p
        step = rz / (p @ q)
        x += step * p
        r -= step * q
        res = np.linalg.norm(r) / nb
        if res <= tol:
            return x, it, res
        z = preconditioner(r)
        rz, rz_old = r @ z, rz
        p = z + (rz / rz_old) * p
    return x, maxiter, res
