r"""Compiled kernels of the tree multigrid: Galerkin refresh, V-cycle and PCG.

They run on the flattened arrays of a :class:`~phasetumour.diffuse.multigrid.hierarchy.TreeHierarchy`
(``sizes``, ``cell_offset``, ``nnz_offset``, ``indptr``, ``indices``, ``aggregate``,
``entry_map``, ``last_colour``), the stored values of every level in one array ``data`` (level 0 first,
the fine matrix) and one ``active`` flag per cell of every level. Inactive rows are the
identity with zero right-hand side and are skipped. The reference of the V-cycle is
pyamg's own cycle on the same levels (:func:`phasetumour.diffuse.multigrid.reference.as_pyamg`).
"""

import numpy as np

from ...core.jit import jit, unsigned


@jit
def gather(source, index, out):
    """``out[k] = source[index[k]]`` (numpy's fancy indexing takes three times longer)."""
    for k in range(out.size):
        out[k] = source[unsigned(index[k])]


@jit
def galerkin(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, entry_map,
             diagonal, data, active, coarse):
    r"""Mark the active rows of level 0 and, if ``coarse``, fill every coarse level in
    place.

    :math:`A_{\ell+1} = P_\ell^T A_\ell P_\ell` restricted to active cells; a coarse
    cell without active children gets the identity row.
    """
    n_levels = sizes.size if coarse else 1
    n0 = sizes[0]
    for i in range(n0):
        flag = 0
        for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
            if indices[k] != i and data[k] != 0.0:
                flag = 1
                break
        active[i] = flag
    for lev in range(n_levels - 1):
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        p0 = c0 + lev
        e0, e1 = nnz_offset[lev + 1], nnz_offset[lev + 2]
        nc = sizes[lev + 1]
        for k in range(unsigned(e0), unsigned(e1)):
            data[k] = 0.0
        for I in range(nc):
            active[c1 + I] = 0
        for i in range(sizes[lev]):
            if active[c0 + i]:
                active[c1 + aggregate[c0 + i]] = 1
        f0 = nnz_offset[lev]
        for i in range(sizes[lev]):
            if not active[c0 + i]:
                continue
            # an inactive column of an active row holds zero (the matrix is symmetric
            # and inactive rows are the identity), so no test per entry
            for k in range(unsigned(f0 + indptr[p0 + i]), unsigned(f0 + indptr[p0 + i + 1])):
                data[unsigned(e0 + entry_map[k])] += data[k]
        for I in range(nc):
            if not active[c1 + I]:
                data[unsigned(diagonal[c1 + I])] = 1.0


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
def inverse_diagonal(diagonal, data, out, count):
    """``out``: the reciprocal of the diagonal of the first ``count`` cells of all levels
    (``diagonal``: the stored entry of each cell's diagonal)."""
    for c in range(count):
        out[c] = 1.0 / data[unsigned(diagonal[c])]


@jit
def _gauss_seidel(indptr, indices, data, inverse, p0, e0, c0, n, active, x, b, forward):
    # x_i += (b_i - sum_j a_ij x_j) / a_ii: the diagonal term cancels, no branch per entry;
    # the cells are numbered colour by colour, so the sweep runs in memory order
    for step in range(n):
        i = step if forward else n - 1 - step
        if not active[c0 + i]:
            continue
        s = b[c0 + i]
        for k in range(unsigned(e0 + indptr[p0 + i]), unsigned(e0 + indptr[p0 + i + 1])):
            s -= data[k] * x[unsigned(c0 + indices[k])]
        x[c0 + i] += s * inverse[c0 + i]


@jit
def vcycle(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, last_colour,
           inverse, data, active, cinv, omega, x, b):
    r"""One V(1,1)-cycle from zero for :math:`A_0 x = b_0`, levels in ``x`` and ``b``.

    ``b[:sizes[0]]`` holds the right-hand side; the result is ``x[:sizes[0]]``. Forward
    Gauss-Seidel before the coarse correction and backward after it keep the cycle
    symmetric, so it preconditions CG; each level's cells are numbered colour by colour
    (``last_colour`` says where its last colour starts) and ``inverse`` is the
    reciprocal diagonal (:func:`inverse_diagonal`). The restricted residual is scaled by
    ``omega``
    (over-correction: piecewise-constant interpolation makes the Galerkin operator too
    stiff for smooth errors, by about two in two dimensions).
    """
    n_levels = sizes.size
    last = n_levels - 1
    for lev in range(last):
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        p0, e0 = c0 + lev, nnz_offset[lev]
        n = sizes[lev]
        for i in range(n):
            x[c0 + i] = 0.0
        _gauss_seidel(indptr, indices, data, inverse, p0, e0, c0, n, active, x, b, True)
        for I in range(sizes[lev + 1]):
            b[c1 + I] = 0.0
        # the last colour's equations hold exactly after the forward sweep
        for i in range(last_colour[lev]):
            if not active[c0 + i]:
                continue
            r = b[c0 + i]
            for k in range(unsigned(e0 + indptr[p0 + i]), unsigned(e0 + indptr[p0 + i + 1])):
                r -= data[k] * x[unsigned(c0 + indices[k])]
            b[c1 + aggregate[c0 + i]] += omega * r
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
        _gauss_seidel(indptr, indices, data, inverse, c0 + lev, nnz_offset[lev], c0, n,
                      active, x, b, False)


@jit
def _matvec(indptr, indices, data, active, x, y):
    for i in range(x.size):
        if not active[i]:
            y[i] = x[i]
            continue
        s = 0.0
        for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
            s += data[k] * x[unsigned(indices[k])]
        y[i] = s


@jit
def pcg(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, last_colour,
        inverse, data, active, cinv, omega, rhs, u, rtol, rtol0, maxiter, xs, bs):
    r"""Preconditioned CG for :math:`A_0 u = \mathrm{rhs}`, ``u`` (the initial guess)
    updated in place; inactive entries of ``u`` are set to zero, their solution.

    Stops when :math:`\|r\| \le \max(\mathrm{rtol}\,\|\mathrm{rhs}\|,\;
    \mathrm{rtol0}\,\|r_0\|)`, Euclidean norms of the finite-volume residual (each row
    integrated over its cell). Returns the iterations, :math:`\|r\|/\|\mathrm{rhs}\|`
    and :math:`\|r_0\|/\|\mathrm{rhs}\|`. ``xs`` and ``bs`` are work arrays over every
    level.
    """
    n = sizes[0]
    pattern = indptr[:n + 1]
    r = np.empty(n)
    p = np.zeros(n)  # so the first update, with beta = 0, is p = z exactly
    q = np.empty(n)
    for i in range(n):
        if not active[i]:
            u[i] = 0.0
    _matvec(pattern, indices, data, active, u, q)
    norm_b = 0.0
    norm_r = 0.0
    for i in range(n):
        r[i] = rhs[i] - q[i]
        norm_b += rhs[i] * rhs[i]
        norm_r += r[i] * r[i]
    if norm_b == 0.0:
        norm_b = 1.0
    norm_r0 = norm_r
    target = max(rtol * rtol * norm_b, rtol0 * rtol0 * norm_r0)
    iterations = 0
    rz = 0.0
    while norm_r > target and iterations < maxiter:
        for i in range(n):
            bs[i] = r[i]
        vcycle(sizes, cell_offset, nnz_offset, indptr, indices, aggregate,
               last_colour, inverse, data, active, cinv, omega, xs, bs)
        # z = xs[:n], the preconditioned residual
        rz_new = 0.0
        for i in range(n):
            rz_new += r[i] * xs[i]
        beta = rz_new / rz if iterations > 0 else 0.0
        for i in range(n):
            p[i] = xs[i] + beta * p[i]
        rz = rz_new
        _matvec(pattern, indices, data, active, p, q)
        pq = 0.0
        for i in range(n):
            pq += p[i] * q[i]
        a = rz / pq
        norm_r = 0.0
        for i in range(n):
            u[i] += a * p[i]
            r[i] -= a * q[i]
            norm_r += r[i] * r[i]
        iterations += 1
    return iterations, np.sqrt(norm_r / norm_b), np.sqrt(norm_r0 / norm_b)
