r"""Compiled kernels of the tree multigrid: Galerkin refresh and V-cycle (the CG around
it: :mod:`.krylov`).

They run on the flattened arrays of a :class:`~phasetumour.diffuse.multigrid.hierarchy.TreeHierarchy`
(``sizes``, ``cell_offset``, ``nnz_offset``, ``indptr``, ``indices``, ``aggregate``,
``entry_map``, ``colour_ptr``, ``colour_start``, ``child_ptr``, ``children``), the
stored values of every level in one array ``data`` (level 0 first, the fine matrix) and
one ``active`` flag per cell of every level. Inactive rows are the identity with zero
right-hand side and are skipped. The reference of the V-cycle is pyamg's own cycle on
the same levels (:func:`phasetumour.diffuse.multigrid.reference.as_pyamg`).

A loop over :data:`~phasetumour.core.parallel.PARALLEL_MIN` cells or more runs on all
threads (:func:`~phasetumour.core.parallel.twin`): a Gauss-Seidel sweep colour by colour
(no two cells of a colour are neighbours), the residuals before the restriction, and the
Galerkin sums coarse row by coarse row (each row gathers its own children's entries in
increasing order). Each gives the same numbers to the bit on any number of threads. The
lighter passes (the permutations, the activity flags and reciprocal diagonals here, the
interpolation) stay serial: each parallel loop adds about half a second to the first
compilation, more than these gain. Level 0's flags and reciprocal diagonal come with the
pressure assembly (:func:`phasetumour.diffuse.kernels.assemble_pressure`), on all
threads; :func:`mark_active` is for a matrix refreshed from the grid's order.
"""

import numpy as np
from numba import prange

from ...core.jit import jit, unsigned
from ...core.parallel import PARALLEL_MIN, twin


@jit
def gather(source, index, out):
    """``out[k] = source[index[k]]`` (numpy's fancy indexing takes three times longer)."""
    for k in range(out.size):
        out[k] = source[unsigned(index[k])]


@jit
def scatter(source, index, out):
    """``out[index[k]] = source[k]``."""
    for k in range(source.size):
        out[unsigned(index[k])] = source[k]


@jit
def mark_active(indptr, indices, data, active, n):
    """``active``: 1 for the first ``n`` rows of level 0 unless they are the identity
    (no non-zero off-diagonal entry)."""
    for i in range(n):
        flag = 0
        for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
            if indices[k] != i and data[k] != 0.0:
                flag = 1
                break
        active[i] = flag


def _galerkin_rows(cell_offset, nnz_offset, indptr, child_ptr, children, entry_map,
                   diagonal, data, active, scale, lev):
    # coarse row I of level lev + 1 is the sum of its children's rows; it is active when
    # one of them is, else the identity
    c0, c1 = cell_offset[lev], cell_offset[lev + 1]
    p0, pc = c0 + lev, c1 + lev + 1
    f0, e0 = nnz_offset[lev], nnz_offset[lev + 1]
    q = c1 - cell_offset[1] + lev
    for I in prange(cell_offset[lev + 2] - c1):
        k0, k1 = unsigned(e0 + indptr[pc + I]), unsigned(e0 + indptr[pc + I + 1])
        for k in range(k0, k1):
            data[k] = 0.0
        flag = 0
        for m in range(unsigned(child_ptr[q + I]), unsigned(child_ptr[q + I + 1])):
            i = children[c0 + m]
            if not active[c0 + i]:
                continue
            flag = 1
            # an inactive column of an active row holds zero (the matrix is symmetric
            # and inactive rows are the identity), so no test per entry
            for k in range(unsigned(f0 + indptr[p0 + i]), unsigned(f0 + indptr[p0 + i + 1])):
                data[unsigned(e0 + entry_map[k])] += data[k]
        active[c1 + I] = flag
        d = unsigned(diagonal[c1 + I])
        if not flag:
            data[d] = 1.0
        elif scale != 1.0:
            # the row sum is the reaction (the flux part sums to zero): it stays, the
            # flux is scaled
            total, own = 0.0, data[d]
            for k in range(k0, k1):
                total += data[k]
                data[k] *= scale
            data[d] = total - scale * (total - own)


_galerkin_rows_serial, _galerkin_rows_parallel = twin(_galerkin_rows)


@jit
def galerkin(sizes, cell_offset, nnz_offset, indptr, indices, child_ptr, children,
             entry_map, diagonal, data, active, scale):
    r"""Fill every coarse level in place from level 0 and its ``active`` flags.

    .. math::
        A_{\ell+1} = s\,P_\ell^T L_\ell P_\ell + P_\ell^T R_\ell P_\ell,

    restricted to active cells, where :math:`A_\ell = L_\ell + R_\ell` splits each
    level into its flux part :math:`L_\ell` (rows summing to zero) and the diagonal
    :math:`R_\ell` of its row sums (the Robin reaction), and :math:`s` is ``scale``
    (1: the Galerkin products). A coarse cell without active children gets the
    identity row.
    """
    for lev in range(sizes.size - 1):
        if sizes[lev + 1] >= PARALLEL_MIN:
            _galerkin_rows_parallel(cell_offset, nnz_offset, indptr, child_ptr, children,
                                    entry_map, diagonal, data, active, scale, lev)
        else:
            _galerkin_rows_serial(cell_offset, nnz_offset, indptr, child_ptr, children,
                                  entry_map, diagonal, data, active, scale, lev)


@jit
def coarse_inverse(sizes, cell_offset, nnz_offset, indptr, indices, data):
    """Dense inverse of the coarsest level's matrix."""
    lev = sizes.size - 1
    n = sizes[lev]
    p0 = cell_offset[lev] + lev
    e0 = nnz_offset[lev]
    dense = np.zeros((n, n))
    for i in range(n):
        for k in range(indptr[p0 + i], indptr[p0 + i + 1]):
            dense[i, indices[e0 + k]] = data[e0 + k]
    return np.linalg.inv(dense)


@jit
def inverse_diagonal(diagonal, data, out, start, stop):
    """``out``: the reciprocal of the diagonal of cells ``start`` to ``stop`` of all
    levels (``diagonal``: the stored entry of each cell's diagonal)."""
    for c in range(start, stop):
        out[c] = 1.0 / data[unsigned(diagonal[c])]


def _relax(indptr, indices, data, inverse, p0, e0, c0, active, x, b, start, stop):
    # x_i += (b_i - sum_j a_ij x_j) / a_ii over cells start..stop of one colour: the
    # diagonal term cancels, no branch per entry
    for i in prange(start, stop):
        if not active[c0 + i]:
            continue
        s = b[c0 + i]
        for k in range(unsigned(e0 + indptr[p0 + i]), unsigned(e0 + indptr[p0 + i + 1])):
            s -= data[k] * x[unsigned(c0 + indices[k])]
        x[c0 + i] += s * inverse[c0 + i]


def _residuals(indptr, indices, data, p0, e0, c0, active, x, b, out, count):
    for i in prange(count):
        r = 0.0
        if active[c0 + i]:
            r = b[c0 + i]
            for k in range(unsigned(e0 + indptr[p0 + i]), unsigned(e0 + indptr[p0 + i + 1])):
                r -= data[k] * x[unsigned(c0 + indices[k])]
        out[i] = r


_relax_serial, _relax_parallel = twin(_relax)
_residuals_serial, _residuals_parallel = twin(_residuals)


@jit
def _gauss_seidel(indptr, indices, data, inverse, p0, e0, c0, starts, active, x, b,
                  forward):
    # colour after colour (in reverse on the way back); each level is numbered colour by
    # colour, so a colour is one run of memory
    n_colours = starts.size - 1
    for step in range(n_colours):
        c = step if forward else n_colours - 1 - step
        start, stop = starts[c], starts[c + 1]
        if stop - start >= PARALLEL_MIN:
            _relax_parallel(indptr, indices, data, inverse, p0, e0, c0, active, x, b,
                            start, stop)
        else:
            _relax_serial(indptr, indices, data, inverse, p0, e0, c0, active, x, b,
                          start, stop)


@jit
def vcycle(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, colour_ptr,
           colour_start, inverse, data, active, cinv, omega, x, b, residual):
    r"""One V(1,1)-cycle from zero for :math:`A_0 x = b_0`, levels in ``x`` and ``b``.

    ``b[:sizes[0]]`` holds the right-hand side; the result is ``x[:sizes[0]]``;
    ``residual`` is work space of ``sizes[0]`` values. Forward
    Gauss-Seidel before the coarse correction and backward after it keep the cycle
    symmetric, so it preconditions CG; each level's cells are numbered colour by colour
    (``colour_start[colour_ptr[l]:colour_ptr[l + 1]]`` says where each starts) and
    ``inverse`` is the reciprocal diagonal (:func:`inverse_diagonal`). The restricted
    residual is scaled by ``omega``, an over-correction for Galerkin products whose flux
    is too stiff (1 with the scaled flux of :func:`galerkin`).
    """
    last = sizes.size - 1
    for lev in range(last):
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        p0, e0 = c0 + lev, nnz_offset[lev]
        n, nc = sizes[lev], sizes[lev + 1]
        starts = colour_start[colour_ptr[lev]:colour_ptr[lev + 1]]
        x[c0:c0 + n] = 0.0
        _gauss_seidel(indptr, indices, data, inverse, p0, e0, c0, starts, active, x, b,
                      True)
        # the last colour's equations hold exactly after the forward sweep: only the
        # others' residuals are restricted, each added to its coarse cell in order
        count = starts[-2]
        if count >= PARALLEL_MIN:
            _residuals_parallel(indptr, indices, data, p0, e0, c0, active, x, b,
                                residual, count)
        else:
            _residuals_serial(indptr, indices, data, p0, e0, c0, active, x, b, residual,
                              count)
        b[c1:c1 + nc] = 0.0
        for i in range(count):
            if active[c0 + i]:
                b[c1 + aggregate[c0 + i]] += omega * residual[i]
    c0 = cell_offset[last]
    n = sizes[last]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += cinv[i, j] * b[c0 + j]
        x[c0 + i] = s if active[c0 + i] else 0.0
    for lev in range(last - 1, -1, -1):
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        n = sizes[lev]
        for i in range(n):
            if active[c0 + i]:
                x[c0 + i] += x[c1 + aggregate[c0 + i]]
        _gauss_seidel(indptr, indices, data, inverse, c0 + lev, nnz_offset[lev], c0,
                      colour_start[colour_ptr[lev]:colour_ptr[lev + 1]], active, x, b,
                      False)
