r"""Compiled kernels of the box multigrid's cycle (:mod:`parametric.multigrid`): Gauss-Seidel
sweeps, restriction and prolongation, the V-cycle and PCG, on the levels of
:mod:`parametric.multigrid.levels` (whose module notes give the layout of the arrays).
"""

import numpy as np

from phasetumour.core.jit import jit


@jit
def _sweep(nx, ny, c0, d0, lo, hi, data, inverse, x, b, forward, five):
    # x_c = (b_c - the off-diagonal part of (A x)_c) / a_cc, lexicographic. The neighbour
    # updated just before (south forward, north backward) is carried as ``prev``, so the
    # chain from one cell to the next is one multiply-subtract. Inactive cells inside a
    # row's range are identity rows with b = 0 and stay at zero.
    if forward:
        for i in range(nx):
            if lo[i] < hi[i]:
                _row_forward(ny, c0 + i * ny, d0 + 9 * i * ny, lo[i], hi[i], data,
                             inverse, x, b, five)
    else:
        for i in range(nx - 1, -1, -1):
            if lo[i] < hi[i]:
                _row_backward(ny, c0 + i * ny, d0 + 9 * i * ny, lo[i], hi[i], data,
                              inverse, x, b, five)


@jit
def _corners(ny, m, k, data, x):
    return (data[k] * x[m - ny - 1] + data[k + 2] * x[m - ny + 1]
            + data[k + 6] * x[m + ny - 1] + data[k + 8] * x[m + ny + 1])


@jit
def _row_forward(ny, row, k0, lo, hi, data, inverse, x, b, five):
    prev = x[row + lo - 1]
    if five:
        for j in range(lo, hi):
            m, k = row + j, k0 + 9 * j
            inv = inverse[m]
            s = (b[m] - data[k + 1] * x[m - ny] - data[k + 7] * x[m + ny]
                 - data[k + 5] * x[m + 1]) * inv
            prev = s - data[k + 3] * inv * prev
            x[m] = prev
    else:
        for j in range(lo, hi):
            m, k = row + j, k0 + 9 * j
            inv = inverse[m]
            s = (b[m] - data[k + 1] * x[m - ny] - data[k + 7] * x[m + ny]
                 - data[k + 5] * x[m + 1] - _corners(ny, m, k, data, x)) * inv
            prev = s - data[k + 3] * inv * prev
            x[m] = prev


@jit
def _row_backward(ny, row, k0, lo, hi, data, inverse, x, b, five):
    prev = x[row + hi]
    if five:
        for j in range(hi - 1, lo - 1, -1):
            m, k = row + j, k0 + 9 * j
            inv = inverse[m]
            s = (b[m] - data[k + 1] * x[m - ny] - data[k + 7] * x[m + ny]
                 - data[k + 3] * x[m - 1]) * inv
            prev = s - data[k + 5] * inv * prev
            x[m] = prev
    else:
        for j in range(hi - 1, lo - 1, -1):
            m, k = row + j, k0 + 9 * j
            inv = inverse[m]
            s = (b[m] - data[k + 1] * x[m - ny] - data[k + 7] * x[m + ny]
                 - data[k + 3] * x[m - 1] - _corners(ny, m, k, data, x)) * inv
            prev = s - data[k + 5] * inv * prev
            x[m] = prev


@jit
def _apply(nx, ny, lo, hi, data, x, y):
    # y = A_0 x on the rows' ranges of level 0, identity rows included
    for i in range(nx):
        row = i * ny
        for j in range(lo[i], hi[i]):
            m = row + j
            k = 9 * m
            y[m] = (data[k + 4] * x[m] + data[k + 1] * x[m - ny] + data[k + 7] * x[m + ny]
                    + data[k + 3] * x[m - 1] + data[k + 5] * x[m + 1])


@jit
def _restrict(n0x, n0y, n1y, c0, c1, d0, lo, hi, data, x, b, ix, wx, t, r, five):
    # b_1 = P^T (b_0 - A_0 x_0): each row's residual into r (offset by 4, zero outside
    # the row's range), gathered along y into the rows t (n0x, n1y) with the weights
    # 1/3, 2/3, 1, 2/3, 1/3 of fine cells 3J - 4 .. 3J, then scattered along x
    for k in range(n0x * n1y):
        t[k] = 0.0
    for k in range(n0y + 8):
        r[k] = 0.0
    third = 1.0 / 3.0
    for i in range(n0x):
        if lo[i] >= hi[i]:
            continue
        row = c0 + i * n0y
        k0 = d0 + 9 * i * n0y
        if five:
            for j in range(lo[i], hi[i]):
                m, k = row + j, k0 + 9 * j
                r[j + 4] = (b[m] - data[k + 4] * x[m] - data[k + 1] * x[m - n0y]
                            - data[k + 7] * x[m + n0y] - data[k + 3] * x[m - 1]
                            - data[k + 5] * x[m + 1])
        else:
            for j in range(lo[i], hi[i]):
                m, k = row + j, k0 + 9 * j
                r[j + 4] = (b[m] - data[k + 4] * x[m] - data[k + 1] * x[m - n0y]
                            - data[k + 7] * x[m + n0y] - data[k + 3] * x[m - 1]
                            - data[k + 5] * x[m + 1] - _corners(n0y, m, k, data, x))
        out = i * n1y
        for J in range((lo[i] + 2) // 3, (hi[i] + 3) // 3 + 1):
            e = 3 * J
            t[out + J] = (third * (r[e] + r[e + 4]) + 2.0 * third * (r[e + 1] + r[e + 3])
                          + r[e + 2])
        for j in range(lo[i], hi[i]):
            r[j + 4] = 0.0
    for i in range(n0x):
        if lo[i] >= hi[i]:
            continue
        for p in range(2):
            w = wx[2 * i + p]
            if w == 0.0:
                continue
            at = c1 + ix[2 * i + p] * n1y
            for J in range(n1y):
                b[at + J] += w * t[i * n1y + J]


@jit
def _prolong(n0x, n0y, n1y, c0, c1, lo, hi, x, ix, wx, iy, wy, t):
    # x_0 += P x_1 on the rows' ranges, along x into one row t (n1y), then along y (the
    # inactive cells this touches are identity rows, which the following sweep zeroes)
    for i in range(n0x):
        if lo[i] >= hi[i]:
            continue
        a0, a1 = c1 + ix[2 * i] * n1y, c1 + ix[2 * i + 1] * n1y
        w0, w1 = wx[2 * i], wx[2 * i + 1]
        for J in range(n1y):
            t[J] = w0 * x[a0 + J] + w1 * x[a1 + J]
        row = c0 + i * n0y
        for j in range(lo[i], hi[i]):
            x[row + j] += wy[2 * j] * t[iy[2 * j]] + wy[2 * j + 1] * t[iy[2 * j + 1]]


@jit
def vcycle(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy,
           row_offset, lo, hi, data, active, inverse, cinv, x, b, work, rows):
    r"""One V(1,1)-cycle from zero for :math:`A_0 x = b_0`, levels in ``x`` and ``b``.

    ``b`` on level 0 holds the right-hand side (zero on inactive cells); the result is
    ``x`` on level 0 (zero on inactive cells). Lexicographic Gauss-Seidel forward before
    the coarse correction and backward after it keeps the cycle symmetric, so it
    preconditions CG. ``inverse``, ``lo``, ``hi``: :func:`prepare`; ``work``: at least
    ``nx[l] * ny[l + 1]`` on every level, ``rows``: ``ny[0] + 8``.
    """
    last = nx.size - 1
    for lev in range(last):
        n0x, n0y, n1y = nx[lev], ny[lev], ny[lev + 1]
        c0, c1, d0 = cell_offset[lev], cell_offset[lev + 1], data_offset[lev]
        xo, yo, r0 = 2 * x_offset[lev], 2 * y_offset[lev], row_offset[lev]
        for k in range(c0, c1):
            x[k] = 0.0
        for k in range(c1, cell_offset[lev + 2]):
            b[k] = 0.0
        _sweep(n0x, n0y, c0, d0, lo[r0:], hi[r0:], data, inverse, x, b, True, lev == 0)
        _restrict(n0x, n0y, n1y, c0, c1, d0, lo[r0:], hi[r0:], data, x, b, ix[xo:], wx[xo:],
                  work, rows, lev == 0)
    c0 = cell_offset[last]
    n = cell_offset[last + 1] - c0
    for k in range(n):
        s = 0.0
        for m in range(n):
            s += cinv[k, m] * b[c0 + m]
        x[c0 + k] = s
    for lev in range(last - 1, -1, -1):
        n0x, n0y, n1y = nx[lev], ny[lev], ny[lev + 1]
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        xo, yo, r0 = 2 * x_offset[lev], 2 * y_offset[lev], row_offset[lev]
        _prolong(n0x, n0y, n1y, c0, c1, lo[r0:], hi[r0:], x, ix[xo:], wx[xo:], iy[yo:],
                 wy[yo:], work)
        _sweep(n0x, n0y, c0, data_offset[lev], lo[r0:], hi[r0:], data, inverse, x, b,
               False, lev == 0)


@jit
def pcg(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, row_offset,
        lo, hi, data, active, inverse, cinv, rhs, u, rtol, maxiter, xs, bs):
    r"""Preconditioned CG for :math:`A_0 u = \mathrm{rhs}`, from ``u`` (updated in place;
    inactive entries are set to zero, their solution).

    Stops when :math:`\|D^{-1/2} r\| \le \mathrm{rtol}\,\|D^{-1/2}\mathrm{rhs}\|`,
    :math:`D` the diagonal of :math:`A_0`: the rule of CG on the Jacobi-scaled system,
    whose iterates these are. Returns the iterations and the scaled relative residual.
    ``xs`` and ``bs`` are work arrays over every level (``bs`` on level 0 holds the
    residual, the cycle's right-hand side).
    """
    n0x, n0y = nx[0], ny[0]
    n = n0x * n0y
    rlo, rhi = lo[:n0x], hi[:n0x]
    res = bs[:n]
    res[:] = 0.0
    p = np.zeros(n)
    q = np.zeros(n)
    work = np.zeros(n)
    rows = np.zeros(n0y + 8)
    for k in range(n):
        if not active[k]:
            u[k] = 0.0
    _apply(n0x, n0y, rlo, rhi, data, u, q)
    norm_b = 0.0
    norm_r = 0.0
    for k in range(n):
        res[k] = rhs[k] - q[k] if active[k] else 0.0
        norm_b += rhs[k] * rhs[k] * inverse[k]
        norm_r += res[k] * res[k] * inverse[k]
    if norm_b == 0.0:
        norm_b = 1.0
    target = rtol * rtol * norm_b
    iterations = 0
    rz = 0.0
    while norm_r > target and iterations < maxiter:
        vcycle(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy,
               row_offset, lo, hi, data, active, inverse, cinv, xs, bs, work, rows)
        rz_new = 0.0
        for k in range(n):
            rz_new += res[k] * xs[k]
        beta = rz_new / rz if iterations > 0 else 0.0
        for k in range(n):
            p[k] = xs[k] + beta * p[k]
        rz = rz_new
        _apply(n0x, n0y, rlo, rhi, data, p, q)
        pq = 0.0
        for k in range(n):
            pq += p[k] * q[k]
        a = rz / pq
        norm_r = 0.0
        for k in range(n):
            u[k] += a * p[k]
            res[k] -= a * q[k]
            norm_r += res[k] * res[k] * inverse[k]
        iterations += 1
    return iterations, np.sqrt(norm_r / norm_b)
