r"""Compiled kernels of the box multigrid (:mod:`parametric.multigrid`): Galerkin levels,
V-cycle and PCG.

Every level :math:`\ell` is a box of ``nx[l] * ny[l]`` cells, numbered ``i * ny + j``,
whose operator is a nine-point stencil: cell ``c`` owns the values
``data[data_offset[l] + 9 c + k]``, the value of offset :math:`(d_i, d_j)` at
:math:`k = 3(d_i + 1) + d_j + 1` (level 0 uses the five of the faces and the centre).
Cells of every level are concatenated (``cell_offset``) in ``active``, ``x`` and ``b``.
Inactive cells hold the identity row and are skipped. Every level keeps a ring of
inactive cells along its box's edges, so an active cell's neighbours all lie in the box.

The interpolation from level :math:`\ell + 1` to level :math:`\ell` is the tensor product
of one-dimensional ones: fine index ``i`` along x takes the coarse indices
``ix[2 (x_offset[l] + i) + p]`` with weights ``wx[...]``, ``p = 0, 1`` (a zero weight is
an unused slot); likewise along y. Its rows on inactive fine cells are zero and the
restriction is its transpose. For level 0 the tables ``fx``, ``gx`` (and ``fy``, ``gy``)
give, for the face between fine indices ``i`` and ``i + 1``, the difference of their two
interpolation rows in at most three slots.
"""

import numpy as np

from phasetumour.core.jit import jit


@jit
def _add_outer(data, d1, n1y, a, ki, wi, mi, kj, wj, mj, flat, di, dj, v):
    # data += a v v^T for v = (wi over ki) x (wj over kj), mi and mj slots used
    m = 0
    for p in range(mi):
        if wi[p] == 0.0:
            continue
        for q in range(mj):
            if wj[q] == 0.0:
                continue
            flat[m] = d1 + 9 * (ki[p] * n1y + kj[q]) + 4
            di[m], dj[m] = ki[p], kj[q]
            v[m] = wi[p] * wj[q]
            m += 1
    for s in range(m):
        av = a * v[s]
        for t in range(m):
            data[flat[s] + 3 * (di[t] - di[s]) + dj[t] - dj[s]] += av * v[t]


@jit
def _galerkin0(nx, ny, cell_offset, data_offset, ix, wx, iy, wy, fx, gx, fy, gy, data,
               active):
    # level 0 -> 1 from A = sum_F a_F (e_i - e_j)(e_i - e_j)^T + diag(row sums)
    n0y, n1y = ny[0], ny[1]
    d1 = data_offset[1]
    ki = np.empty(3, dtype=np.int64)
    kj = np.empty(3, dtype=np.int64)
    wi = np.empty(3)
    wj = np.empty(3)
    flat = np.empty(6, dtype=np.int64)
    di = np.empty(6, dtype=np.int64)
    dj = np.empty(6, dtype=np.int64)
    v = np.empty(6)
    for i in range(nx[0]):
        for j in range(n0y):
            c = i * n0y + j
            if not active[c]:
                continue
            k = 9 * c
            for p in range(2):
                ki[p], wi[p] = ix[2 * i + p], wx[2 * i + p]
                kj[p], wj[p] = iy[2 * j + p], wy[2 * j + p]
            for p in range(2):
                for q in range(2):
                    if wi[p] * wj[q] != 0.0:
                        active[cell_offset[1] + ki[p] * n1y + kj[q]] = 1
            rowsum = data[k + 4] + data[k + 1] + data[k + 3] + data[k + 5] + data[k + 7]
            if abs(rowsum) > 1e-13 * data[k + 4]:
                _add_outer(data, d1, n1y, rowsum, ki, wi, 2, kj, wj, 2, flat, di, dj, v)
            east = -data[k + 7]
            if east != 0.0:
                for p in range(3):
                    ki[p], wi[p] = fx[3 * i + p], gx[3 * i + p]
                _add_outer(data, d1, n1y, east, ki, wi, 3, kj, wj, 2, flat, di, dj, v)
            north = -data[k + 5]
            if north != 0.0:
                for p in range(2):
                    ki[p], wi[p] = ix[2 * i + p], wx[2 * i + p]
                for q in range(3):
                    kj[q], wj[q] = fy[3 * j + q], gy[3 * j + q]
                _add_outer(data, d1, n1y, north, ki, wi, 2, kj, wj, 3, flat, di, dj, v)


@jit
def galerkin(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, fx, gx,
             fy, gy, data, active):
    r"""Fill every coarse level in place from level 0's values and active cells.

    :math:`A_{\ell+1} = P_\ell^T A_\ell P_\ell`, and a coarse cell is active when an
    active fine cell interpolates from it; an inactive coarse cell gets the identity row.
    Level 0's product is summed face by face (a face adds its aperture times the outer
    product of the difference of its cells' interpolation rows), the others entry by
    entry.
    """
    n_levels = nx.size
    for k in range(data_offset[1], data_offset[n_levels]):
        data[k] = 0.0
    for k in range(cell_offset[1], cell_offset[n_levels]):
        active[k] = 0
    if n_levels > 1:
        _galerkin0(nx, ny, cell_offset, data_offset, ix, wx, iy, wy, fx, gx, fy, gy, data,
                   active)
    for lev in range(1, n_levels - 1):
        n0y, n1y = ny[lev], ny[lev + 1]
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        d0, d1 = data_offset[lev], data_offset[lev + 1]
        xo, yo = 2 * x_offset[lev], 2 * y_offset[lev]
        for i in range(nx[lev]):
            for j in range(n0y):
                c = i * n0y + j
                if not active[c0 + c]:
                    continue
                for p in range(2):
                    wi = wx[xo + 2 * i + p]
                    if wi == 0.0:
                        continue
                    I = ix[xo + 2 * i + p]
                    for q in range(2):
                        wj = wy[yo + 2 * j + q]
                        if wj == 0.0:
                            continue
                        J = iy[yo + 2 * j + q]
                        active[c1 + I * n1y + J] = 1
                        row = d1 + 9 * (I * n1y + J) + 4 - 3 * I - J
                        for di in range(3):
                            ii = i + di - 1
                            for dj in range(3):
                                a = data[d0 + 9 * c + 3 * di + dj]
                                if a == 0.0:
                                    continue
                                a *= wi * wj
                                jj = j + dj - 1
                                for p2 in range(2):
                                    wk = wx[xo + 2 * ii + p2]
                                    if wk == 0.0:
                                        continue
                                    at = row + 3 * ix[xo + 2 * ii + p2]
                                    for q2 in range(2):
                                        wl = wy[yo + 2 * jj + q2]
                                        if wl != 0.0:
                                            data[at + iy[yo + 2 * jj + q2]] += a * wk * wl
    for lev in range(1, n_levels):
        for c in range(cell_offset[lev + 1] - cell_offset[lev]):
            if not active[cell_offset[lev] + c]:
                data[data_offset[lev] + 9 * c + 4] = 1.0


@jit
def coarse_inverse(nx, ny, cell_offset, data_offset, data, active):
    """Dense inverse of the coarsest level's matrix over its active cells (zero
    elsewhere)."""
    lev = nx.size - 1
    n0y = ny[lev]
    c0, d0 = cell_offset[lev], data_offset[lev]
    n = cell_offset[lev + 1] - c0
    dense = np.zeros((n, n))
    for c in range(n):
        if not active[c0 + c]:
            dense[c, c] = 1.0
            continue
        for di in range(3):
            for dj in range(3):
                a = data[d0 + 9 * c + 3 * di + dj]
                if a != 0.0:
                    dense[c, c + (di - 1) * n0y + dj - 1] = a
    inverse = np.linalg.inv(dense)
    for c in range(n):
        if not active[c0 + c]:
            inverse[c, c] = 0.0
    return inverse


@jit
def inverse_diagonal(cell_offset, data_offset, data, out):
    """``out``: the reciprocal of every level's diagonal, over all levels' cells."""
    for c in range(cell_offset[-1]):
        out[c] = 1.0 / data[9 * c + 4]


@jit
def _sweep(nx, ny, c0, d0, data, inverse, x, b, forward, five):
    # x_c = (b_c - the off-diagonal part of (A x)_c) / a_cc, lexicographic over the
    # interior cells; inactive cells are identity rows with b = 0 and stay at zero
    for step in range(1, nx - 1):
        i = step if forward else nx - 1 - step
        for t in range(1, ny - 1):
            j = t if forward else ny - 1 - t
            m = c0 + i * ny + j
            k = d0 + 9 * (m - c0)
            s = (b[m] - data[k + 1] * x[m - ny] - data[k + 7] * x[m + ny]
                 - data[k + 3] * x[m - 1] - data[k + 5] * x[m + 1])
            if not five:
                s -= (data[k] * x[m - ny - 1] + data[k + 2] * x[m - ny + 1]
                      + data[k + 6] * x[m + ny - 1] + data[k + 8] * x[m + ny + 1])
            x[m] = s * inverse[m]


@jit
def _apply(nx, ny, c0, d0, data, x, y, five):
    # y = A x on the interior cells of one level, identity rows included
    for i in range(1, nx - 1):
        for j in range(1, ny - 1):
            m = c0 + i * ny + j
            k = d0 + 9 * (m - c0)
            s = (data[k + 4] * x[m] + data[k + 1] * x[m - ny] + data[k + 7] * x[m + ny]
                 + data[k + 3] * x[m - 1] + data[k + 5] * x[m + 1])
            if not five:
                s += (data[k] * x[m - ny - 1] + data[k + 2] * x[m - ny + 1]
                      + data[k + 6] * x[m + ny - 1] + data[k + 8] * x[m + ny + 1])
            y[m - c0] = s


@jit
def vcycle(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, data,
           active, inverse, cinv, x, b, work):
    r"""One V(1,1)-cycle from zero for :math:`A_0 x = b_0`, levels in ``x`` and ``b``.

    ``b`` on level 0 holds the right-hand side (zero on inactive cells); the result is
    ``x`` on level 0. Lexicographic Gauss-Seidel forward before the coarse correction
    and backward after it keeps the cycle symmetric, so it preconditions CG.
    ``inverse``: :func:`inverse_diagonal`; ``work``: level 0's size.
    """
    last = nx.size - 1
    for lev in range(last):
        n0x, n0y, n1y = nx[lev], ny[lev], ny[lev + 1]
        c0, c1, d0 = cell_offset[lev], cell_offset[lev + 1], data_offset[lev]
        xo, yo = 2 * x_offset[lev], 2 * y_offset[lev]
        for k in range(c0, c1):
            x[k] = 0.0
        _sweep(n0x, n0y, c0, d0, data, inverse, x, b, True, lev == 0)
        _apply(n0x, n0y, c0, d0, data, x, work, lev == 0)
        for k in range(c1, cell_offset[lev + 2]):
            b[k] = 0.0
        for i in range(1, n0x - 1):
            for j in range(1, n0y - 1):
                c = i * n0y + j
                if not active[c0 + c]:
                    continue
                s = b[c0 + c] - work[c]
                for p in range(2):
                    wi = wx[xo + 2 * i + p] * s
                    at = c1 + ix[xo + 2 * i + p] * n1y
                    b[at + iy[yo + 2 * j]] += wi * wy[yo + 2 * j]
                    b[at + iy[yo + 2 * j + 1]] += wi * wy[yo + 2 * j + 1]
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
        xo, yo = 2 * x_offset[lev], 2 * y_offset[lev]
        for i in range(1, n0x - 1):
            for j in range(1, n0y - 1):
                c = i * n0y + j
                if not active[c0 + c]:
                    continue
                s = 0.0
                for p in range(2):
                    at = c1 + ix[xo + 2 * i + p] * n1y
                    t = x[at + iy[yo + 2 * j]] * wy[yo + 2 * j]
                    t += x[at + iy[yo + 2 * j + 1]] * wy[yo + 2 * j + 1]
                    s += wx[xo + 2 * i + p] * t
                x[c0 + c] += s
        _sweep(n0x, n0y, c0, data_offset[lev], data, inverse, x, b, False, lev == 0)


@jit
def pcg(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, data,
        active, inverse, cinv, rhs, u, rtol, maxiter, xs, bs):
    r"""Preconditioned CG for :math:`A_0 u = \mathrm{rhs}`, from ``u`` (updated in place;
    inactive entries are set to zero, their solution).

    Stops when :math:`\|D^{-1/2} r\| \le \mathrm{rtol}\,\|D^{-1/2}\mathrm{rhs}\|`,
    :math:`D` the diagonal of :math:`A_0`: the rule of CG on the Jacobi-scaled system,
    whose iterates these are. Returns the iterations and the scaled relative residual.
    ``xs`` and ``bs`` are work arrays over every level.
    """
    n0x, n0y = nx[0], ny[0]
    n = n0x * n0y
    res = np.zeros(n)
    z = np.zeros(n)
    p = np.zeros(n)
    q = np.zeros(n)
    work = np.zeros(n)
    for k in range(n):
        if not active[k]:
            u[k] = 0.0
    _apply(n0x, n0y, 0, 0, data, u, q, True)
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
        for k in range(n):
            bs[k] = res[k]
        vcycle(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, data,
               active, inverse, cinv, xs, bs, work)
        rz_new = 0.0
        for k in range(n):
            z[k] = xs[k]
            rz_new += res[k] * z[k]
        beta = rz_new / rz if iterations > 0 else 0.0
        for k in range(n):
            p[k] = z[k] + beta * p[k]
        rz = rz_new
        _apply(n0x, n0y, 0, 0, data, p, q, True)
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
