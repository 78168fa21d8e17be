r"""Compiled kernels of the box multigrid's levels (:mod:`parametric.multigrid`): level 0
from the cut-cell scheme, the Galerkin products of the coarser levels, their reciprocal
diagonals and row ranges, the coarsest pseudo-inverse, and the transfer of a solution
from one grid to another (the warm start).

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
restriction is its transpose.
"""

import numpy as np

from phasetumour.core.jit import jit


@jit
def load(ny, i, j, apertures, piece_cell, robin, robin_rhs, source, data, active, rhs):
    r"""Level 0 of a box of ``ny`` columns from the scheme of :mod:`parametric.bulk`:
    ``data``, ``active`` and ``rhs`` over the box, identity rows off the kept cells.

    Kept cell ``c`` at ``(i[c], j[c])`` gets :math:`-a_F` towards its neighbours, the
    diagonal :math:`\sum_F a_F + \sum_p` ``robin`` and the right-hand side
    :math:`\sum_p` ``robin_rhs`` :math:`-` ``source``, the sums over its boundary pieces
    (``piece_cell``) taken in piece order, as :func:`numpy.bincount` does.
    """
    data[:] = 0.0
    active[:] = 0
    rhs[:] = 0.0
    for m in range(rhs.size):
        data[9 * m + 4] = 1.0
    n = i.size
    diag = np.zeros(n)
    b = np.zeros(n)
    for p in range(piece_cell.size):
        diag[piece_cell[p]] += robin[p]
        b[piece_cell[p]] += robin_rhs[p]
    for c in range(n):
        m = i[c] * ny + j[c]
        k = 9 * m
        a_w, a_e, a_s, a_n = apertures[c, 0], apertures[c, 1], apertures[c, 2], apertures[c, 3]
        data[k + 1], data[k + 7], data[k + 3], data[k + 5] = -a_w, -a_e, -a_s, -a_n
        data[k + 4] = (((a_w + a_e) + a_s) + a_n) + diag[c]
        active[m] = 1
        rhs[m] = b[c] - source[c]


@jit
def transfer(origin_x, origin_y, h, index, u, x, y, out):
    r"""``out[c]``: the bilinear interpolation at ``(x[c], y[c])`` of the values ``u`` of
    the kept cells of another grid of the same ``h`` (lower-left corner ``origin``, kept
    cell numbers ``index``), its weights renormalised over the kept cells among the four
    nearest centres; zero where none is kept. A starting guess for CG."""
    nx, ny = index.shape
    for c in range(x.size):
        fx = (x[c] - origin_x) / h - 0.5
        fy = (y[c] - origin_y) / h - 0.5
        i0, j0 = int(np.floor(fx)), int(np.floor(fy))
        tx, ty = fx - i0, fy - j0
        total = 0.0
        weight = 0.0
        for di in range(2):
            i = i0 + di
            if i < 0 or i >= nx:
                continue
            wx = tx if di else 1.0 - tx
            for dj in range(2):
                j = j0 + dj
                if j < 0 or j >= ny or index[i, j] < 0:
                    continue
                w = wx * (ty if dj else 1.0 - ty)
                total += w * u[index[i, j]]
                weight += w
        out[c] = total / weight if weight > 0.0 else 0.0


@jit
def _coarsen_y(nx, ny, my, src, src_active, iy, wy, dst, dst_active):
    # dst = (I x Py)^T src (I x Py), rows of inactive source cells taken as zero: the
    # box (nx, ny) becomes (nx, my)
    for i in range(nx):
        for j in range(ny):
            c = i * ny + j
            if not src_active[c]:
                continue
            for q in range(2):
                v = wy[2 * j + q]
                if v == 0.0:
                    continue
                o = i * my + iy[2 * j + q]
                dst_active[o] = 1
                base = 9 * o + 1 - iy[2 * j + q]
                for di in range(3):
                    for dj in range(3):
                        a = src[9 * c + 3 * di + dj]
                        if a == 0.0:
                            continue
                        a *= v
                        jj = j + dj - 1
                        for q2 in range(2):
                            dst[base + 3 * di + iy[2 * jj + q2]] += a * wy[2 * jj + q2]


@jit
def _coarsen_x(nx, ny, src, src_active, ix, wx, dst, dst_active):
    # dst = (Px x I)^T src (Px x I), rows of inactive source cells taken as zero: the
    # box (nx, ny) becomes (mx, ny)
    for i in range(nx):
        for j in range(ny):
            c = i * ny + j
            if not src_active[c]:
                continue
            for p in range(2):
                w = wx[2 * i + p]
                if w == 0.0:
                    continue
                o = ix[2 * i + p] * ny + j
                dst_active[o] = 1
                base = 9 * o + 3 - 3 * ix[2 * i + p]
                for di in range(3):
                    ii = i + di - 1
                    for dj in range(3):
                        a = src[9 * c + 3 * di + dj]
                        if a == 0.0:
                            continue
                        a *= w
                        for p2 in range(2):
                            dst[base + 3 * ix[2 * ii + p2] + dj] += a * wx[2 * ii + p2]


@jit
def galerkin(nx, ny, cell_offset, data_offset, x_offset, ix, wx, y_offset, iy, wy, data,
             active, half, half_active):
    r"""Fill every coarse level in place from level 0's values and active cells.

    :math:`A_{\ell+1} = P_\ell^T A_\ell P_\ell` with the rows of inactive cells taken as
    zero, in two passes, :math:`P = P_x \otimes P_y`: along y into the work arrays
    ``half`` and ``half_active`` (a box of ``nx[l] * ny[l + 1]`` cells), then along x. A
    coarse cell is active when an active fine cell interpolates from it; an inactive
    coarse cell gets the identity row.
    """
    n_levels = nx.size
    for k in range(data_offset[1], data_offset[n_levels]):
        data[k] = 0.0
    for k in range(cell_offset[1], cell_offset[n_levels]):
        active[k] = 0
    for lev in range(n_levels - 1):
        n0x, n0y, n1y = nx[lev], ny[lev], ny[lev + 1]
        c0, c1 = cell_offset[lev], cell_offset[lev + 1]
        d0, d1 = data_offset[lev], data_offset[lev + 1]
        xo, yo = 2 * x_offset[lev], 2 * y_offset[lev]
        cells = n0x * n1y
        half[:9 * cells] = 0.0
        half_active[:cells] = 0
        _coarsen_y(n0x, n0y, n1y, data[d0:d1], active[c0:c1], iy[yo:yo + 2 * n0y],
                   wy[yo:yo + 2 * n0y], half, half_active)
        _coarsen_x(n0x, n1y, half, half_active, ix[xo:xo + 2 * n0x], wx[xo:xo + 2 * n0x],
                   data[d1:data_offset[lev + 2]], active[c1:cell_offset[lev + 2]])
    for lev in range(1, n_levels):
        for c in range(cell_offset[lev + 1] - cell_offset[lev]):
            if not active[cell_offset[lev] + c]:
                data[data_offset[lev] + 9 * c + 4] = 1.0


@jit
def coarse_inverse(nx, ny, cell_offset, data_offset, data, active):
    """Pseudo-inverse of the coarsest level's matrix over its box, zero on the inactive
    cells (computed on the active ones). The Galerkin product is only semi-definite where
    a thin part of the polygon leaves more active coarse cells than fine ones to tell
    them apart."""
    lev = nx.size - 1
    n0y = ny[lev]
    c0, d0 = cell_offset[lev], data_offset[lev]
    n = cell_offset[lev + 1] - c0
    number = np.full(n, -1, dtype=np.int64)
    cells = np.flatnonzero(active[c0:c0 + n])
    for r in range(cells.size):
        number[cells[r]] = r
    dense = np.zeros((cells.size, cells.size))
    for r in range(cells.size):
        c = cells[r]
        for di in range(3):
            for dj in range(3):
                a = data[d0 + 9 * c + 3 * di + dj]
                if a != 0.0:
                    dense[r, number[c + (di - 1) * n0y + dj - 1]] = a
    small = np.linalg.pinv(dense)
    inverse = np.zeros((n, n))
    for r in range(cells.size):
        for q in range(cells.size):
            inverse[cells[r], cells[q]] = small[r, q]
    return inverse


@jit
def prepare(nx, ny, cell_offset, row_offset, data, active, inverse, lo, hi):
    """Reciprocal diagonals of every level (``inverse``) and, per row of every level, the
    range ``lo <= j < hi`` holding its active cells (empty for a row without any): the
    loops of the cycle visit these ranges only."""
    for c in range(cell_offset[-1]):
        inverse[c] = 1.0 / data[9 * c + 4]
    for lev in range(nx.size):
        c0, n0y = cell_offset[lev], ny[lev]
        for i in range(nx[lev]):
            first, last = n0y, 0
            for j in range(n0y):
                if active[c0 + i * n0y + j]:
                    first = min(first, j)
                    last = j + 1
            lo[row_offset[lev] + i] = first
            hi[row_offset[lev] + i] = max(last, first)
