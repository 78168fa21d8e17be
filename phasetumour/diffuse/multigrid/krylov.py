r"""Preconditioned CG on the tree multigrid, in one compiled call.

The products and updates of a CG iteration run on all threads, in blocks of
:data:`~phasetumour.core.parallel.BLOCK` rows whose shares of each inner product are
added in order, so an iteration gives the same numbers on any number of threads. Each
pass does what one pass over the vectors can: the product with its inner product, and
the update of ``u`` and ``r`` with the new residual norm and the next cycle's input.
"""

import numpy as np
from numba import prange

from ...core.jit import jit, unsigned
from ...core.parallel import BLOCK, PARALLEL_MIN, dot, n_blocks, twin
from .kernels import vcycle


def _product(indptr, indices, data, active, x, y, n, partial):
    # y = A x (inactive rows are the identity), and each block's share of x.y
    for blk in prange(partial.size):
        s = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            if not active[i]:
                t = x[i]
            else:
                t = 0.0
                for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                    t += data[k] * x[unsigned(indices[k])]
            y[i] = t
            s += x[i] * t
        partial[blk] = s


def _update(u, r, p, q, a, copy, n, partial):
    # u += a p, r -= a q, copy = r, and each block's share of r.r
    for blk in prange(partial.size):
        s = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            u[i] += a * p[i]
            r[i] -= a * q[i]
            copy[i] = r[i]
            s += r[i] * r[i]
        partial[blk] = s


def _residual(indptr, indices, data, active, u, rhs, r, copy, n, partial_rr, partial_bb):
    # r = rhs - A u, copy = r, and each block's shares of r.r and rhs.rhs
    for blk in prange(partial_rr.size):
        rr = 0.0
        bb = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            if not active[i]:
                t = u[i]
            else:
                t = 0.0
                for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                    t += data[k] * u[unsigned(indices[k])]
            ri = rhs[i] - t
            r[i] = ri
            copy[i] = ri
            rr += ri * ri
            bb += rhs[i] * rhs[i]
        partial_rr[blk] = rr
        partial_bb[blk] = bb


def _offset_sums(indptr, indices, data, active, tissue, r, n, partial_wr, partial_waw):
    # each block's share of w.r and w.A w, w the indicator of the active tissue cells
    for blk in prange(partial_wr.size):
        wr = 0.0
        waw = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            if tissue[i] and active[i]:
                wr += r[i]
                for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                    if tissue[unsigned(indices[k])] and active[unsigned(indices[k])]:
                        waw += data[k]
        partial_wr[blk] = wr
        partial_waw[blk] = waw


_product_serial, _product_parallel = twin(_product)
_update_serial, _update_parallel = twin(_update)
_residual_serial, _residual_parallel = twin(_residual)
_offset_sums_serial, _offset_sums_parallel = twin(_offset_sums)


@jit
def _total(partial):
    s = 0.0
    for blk in range(partial.size):
        s += partial[blk]
    return s


@jit
def product_dot(indptr, indices, data, active, x, y, n):
    """``y = A x`` on level 0 (``active`` rows; the others are the identity), and
    :math:`x\\cdot y` added block by block."""
    partial = np.empty(n_blocks(n))
    if n >= PARALLEL_MIN:
        _product_parallel(indptr, indices, data, active, x, y, n, partial)
    else:
        _product_serial(indptr, indices, data, active, x, y, n, partial)
    return _total(partial)


@jit
def residual_norms(indptr, indices, data, active, u, rhs, r, copy, n):
    """``r = rhs - A u`` and ``copy = r`` on level 0, and the squared norms of ``rhs``
    and ``r``, each added block by block as :func:`~phasetumour.core.parallel.dot`
    adds them (one pass where a product, a difference and two inner products took
    four)."""
    partial_rr, partial_bb = np.empty(n_blocks(n)), np.empty(n_blocks(n))
    if n >= PARALLEL_MIN:
        _residual_parallel(indptr, indices, data, active, u, rhs, r, copy, n, partial_rr,
                           partial_bb)
    else:
        _residual_serial(indptr, indices, data, active, u, rhs, r, copy, n, partial_rr,
                         partial_bb)
    return _total(partial_bb), _total(partial_rr)


@jit
def tissue_offset(indptr, indices, data, active, tissue, r, n):
    r"""The Galerkin correction of :math:`u` along the tissue's indicator :math:`w`
    (1 where ``tissue`` and ``active``): :math:`c = w\cdot r / w\cdot Aw` for the
    residual ``r`` (0 without tissue). Adding :math:`c\,w` removes the error's part
    along :math:`w` in the energy norm."""
    m = n_blocks(n)
    partial_wr, partial_waw = np.empty(m), np.empty(m)
    if n >= PARALLEL_MIN:
        _offset_sums_parallel(indptr, indices, data, active, tissue, r, n, partial_wr,
                              partial_waw)
    else:
        _offset_sums_serial(indptr, indices, data, active, tissue, r, n, partial_wr,
                            partial_waw)
    waw = _total(partial_waw)
    return _total(partial_wr) / waw if waw > 0.0 else 0.0


@jit
def _step(u, r, p, q, a, copy, n):
    partial = np.empty(n_blocks(n))
    if n >= PARALLEL_MIN:
        _update_parallel(u, r, p, q, a, copy, n, partial)
    else:
        _update_serial(u, r, p, q, a, copy, n, partial)
    return _total(partial)


@jit
def pcg(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, colour_ptr,
        colour_start, inverse, data, active, cinv, omega, rhs, u, rtol, rtol0, maxiter,
        tissue, xs, bs, rs, r, p, q):
    r"""Preconditioned CG for :math:`A_0 u = \mathrm{rhs}`, ``u`` (the initial guess)
    updated in place; inactive entries of ``u`` are set to zero, their solution.

    Stops when :math:`\|r\| \le \max(\mathrm{rtol}\,\|\mathrm{rhs}\|,\;
    \mathrm{rtol0}\,\|r_0\|)`, Euclidean norms of the finite-volume residual (each row
    integrated over its cell). Returns the iterations, :math:`\|r\|/\|\mathrm{rhs}\|`
    and :math:`\|r_0\|/\|\mathrm{rhs}\|` (the residual of the last iterate, before
    the offset's correction below, which the stopping test saw). ``xs`` and
    ``bs`` are work arrays over every level, ``rs``, ``r``, ``p`` and ``q`` over level 0
    (held by the caller, so a solve allocates nothing).

    After the last iteration, :math:`u` on the active cells flagged in ``tissue`` is
    shifted by the Galerkin correction along their indicator :math:`w`
    (:func:`tissue_offset`). A few iterations leave most of their error in the
    smoothest mode, which the energy norm weights least: a warm start's error is what
    the step changed, nearly a constant over the tissue, and after two iterations its
    mean over the band was still 3 % of it (against 0.2 % once shifted), the same sign
    every step, so the pressure lagged.
    """
    n = sizes[0]
    pattern = indptr[:n + 1]
    for i in range(n):
        p[i] = 0.0  # so the first update, with beta = 0, is p = z exactly
        if not active[i]:
            u[i] = 0.0
    norm_b, norm_r = residual_norms(pattern, indices, data, active, u, rhs, r, bs, n)
    if norm_b == 0.0:
        norm_b = 1.0
    norm_r0 = norm_r
    target = max(rtol * rtol * norm_b, rtol0 * rtol0 * norm_r0)
    iterations = 0
    rz = 0.0
    while norm_r > target and iterations < maxiter:
        vcycle(sizes, cell_offset, nnz_offset, indptr, indices, aggregate, colour_ptr,
               colour_start, inverse, data, active, cinv, omega, xs, bs, rs)
        # z = xs[:n], the preconditioned residual
        rz_new = dot(r, xs, n)
        beta = rz_new / rz if iterations > 0 else 0.0
        for i in range(n):
            p[i] = xs[i] + beta * p[i]
        rz = rz_new
        a = rz / product_dot(pattern, indices, data, active, p, q, n)
        norm_r = _step(u, r, p, q, a, bs, n)  # and bs = r, the next cycle's input
        iterations += 1
    if iterations > 0:
        offset = tissue_offset(pattern, indices, data, active, tissue, r, n)
        for i in range(n):
            if tissue[i] and active[i]:
                u[i] += offset
    return iterations, np.sqrt(norm_r / norm_b), np.sqrt(norm_r0 / norm_b)
