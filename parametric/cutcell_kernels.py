r"""Compiled kernels of the cut-cell geometry (:mod:`parametric.cutcell`): the edges cut
at the grid lines, the face apertures and the cell moments.

Each computes what the numpy function of the same name in :mod:`parametric.cutcell`
does (those are their references, tested against them), in one pass over the edges or
sub-segments instead of a dozen array operations: on the fronts of ``bench`` the three
took about 0.55 ms of a step's 1.3 ms of geometry. Inputs are the polygon ``q`` in cell
units, an ``(N, 2)`` float array.
"""

import numpy as np

from phasetumour.core.jit import jit


@jit
def split(q, tiny):
    r"""Every edge cut at the grid lines it crosses (see :func:`parametric.cutcell._split`).

    The points along an edge are its start, its crossings of the lines
    :math:`x = k` and :math:`y = k` strictly between its ends, in increasing :math:`t`
    (an x crossing before a y crossing at the same :math:`t`), and its end, which comes
    before any crossing that rounds to :math:`t = 1`. Consecutive points farther apart
    than ``tiny`` give a sub-segment.

    Returns
    -------
    e, t0, t1, p0, p1 : the edge, parameter range and end points of each sub-segment.
    """
    n = q.shape[0]
    total = n
    for e in range(n):
        b = (e + 1) % n
        for axis in range(2):
            lo, hi = min(q[e, axis], q[b, axis]), max(q[e, axis], q[b, axis])
            total += max(int(np.ceil(hi)) - (int(np.floor(lo)) + 1), 0)
    out_e = np.empty(total, dtype=np.int64)
    out_t0 = np.empty(total)
    out_t1 = np.empty(total)
    out_p0 = np.empty((total, 2))
    out_p1 = np.empty((total, 2))
    m = 0
    for e in range(n):
        b = (e + 1) % n
        ax, ay = q[e, 0], q[e, 1]
        dx, dy = q[b, 0] - ax, q[b, 1] - ay
        # crossings of x = k: k from kx0 in steps of sx, nx of them, in increasing t
        lo, hi = min(ax, q[b, 0]), max(ax, q[b, 0])
        first = int(np.floor(lo)) + 1
        nx = max(int(np.ceil(hi)) - first, 0)
        kx, sx = (first, 1) if dx > 0 else (first + nx - 1, -1)
        lo, hi = min(ay, q[b, 1]), max(ay, q[b, 1])
        first = int(np.floor(lo)) + 1
        ny = max(int(np.ceil(hi)) - first, 0)
        ky, sy = (first, 1) if dy > 0 else (first + ny - 1, -1)
        px, py, pt = ax, ay, 0.0
        ix = iy = 0
        ended = False
        while True:
            tx = (kx + sx * ix - ax) / dx if ix < nx else 2.0
            ty = (ky + sy * iy - ay) / dy if iy < ny else 2.0
            if not ended and min(tx, ty) >= 1.0:
                t, cx, cy = 1.0, q[b, 0], q[b, 1]
                ended = True
            elif ix < nx and tx <= ty:
                t = tx
                cx, cy = float(kx + sx * ix), ay + t * dy
                ix += 1
            elif iy < ny:
                t = ty
                cx, cy = ax + t * dx, float(ky + sy * iy)
                iy += 1
            else:
                break
            if np.hypot(cx - px, cy - py) > tiny:
                out_e[m], out_t0[m], out_t1[m] = e, pt, t
                out_p0[m, 0], out_p0[m, 1] = px, py
                out_p1[m, 0], out_p1[m, 1] = cx, cy
                m += 1
            px, py, pt = cx, cy, t
    return out_e[:m], out_t0[:m], out_t1[:m], out_p0[:m], out_p1[:m]


@jit
def _line_crossings(q, axis, n_lines, n_cells, out):
    # out[k, r] (k < n_lines, r < n_cells): the signed aperture of the face of cell r
    # on line k, from the crossings counted half-open (see cutcell._crossings)
    n = q.shape[0]
    other = 1 - axis
    below = np.zeros((n_lines, n_cells))
    for e in range(n):
        b = (e + 1) % n
        a0, b0 = q[e, axis], q[b, axis]
        lo, hi = min(a0, b0), max(a0, b0)
        d_axis, d_other = b0 - a0, q[b, other] - q[e, other]
        if axis == 0:
            sign = 1.0 if d_axis < 0 else -1.0
        else:
            sign = 1.0 if d_axis > 0 else -1.0
        for k in range(int(np.floor(lo)) + 1, int(np.floor(hi)) + 1):
            s = q[e, other] + (k - a0) * d_other / d_axis
            r = int(np.floor(s))
            out[k, r] += sign * (s - r)
            if r > 0:
                below[k, r - 1] += sign
    for k in range(n_lines):
        acc = 0.0
        for r in range(n_cells - 1, -1, -1):
            acc += below[k, r]
            out[k, r] += acc


@jit
def apertures(q, nx, ny):
    """Signed apertures of all grid faces before clipping: ``ax[k, j]`` on the line
    x = k, ``ay[i, k]`` on y = k (see :func:`parametric.cutcell._apertures`)."""
    ax = np.zeros((nx + 1, ny))
    _line_crossings(q, 0, nx + 1, ny, ax)
    ay = np.zeros((ny + 1, nx))
    _line_crossings(q, 1, ny + 1, nx, ay)
    return ax, ay.T


@jit
def moments(ci, cj, p0, p1, nx, ny):
    r"""Area and first moments of :math:`\Omega \cap C` for every cell, in cell units
    from each cell's lower-left corner (see :func:`parametric.cutcell._moments`)."""
    area = np.zeros((nx, ny))
    mx = np.zeros((nx, ny))
    my = np.zeros((nx, ny))
    strip = np.zeros((nx, ny))
    strip_x = np.zeros((nx, ny))
    for s in range(ci.size):
        i, j = ci[s], cj[s]
        x0, y0 = p0[s, 0] - i, p0[s, 1] - j
        dx, dy = p1[s, 0] - p0[s, 0], p1[s, 1] - p0[s, 1]
        y1 = y0 + dy
        area[i, j] += -dx * (y0 + 0.5 * dy)
        mx[i, j] += -dx * (x0 * y0 + 0.5 * (x0 * dy + y0 * dx) + dx * dy / 3.0)
        my[i, j] += -dx * (y0 * y0 + y0 * y1 + y1 * y1) / 6.0
        if j > 0:
            strip[i, j - 1] += -dx
            strip_x[i, j - 1] += -dx * (x0 + 0.5 * dx)
    for i in range(nx):
        acc = 0.0
        acc_x = 0.0
        for j in range(ny - 1, -1, -1):
            acc += strip[i, j]
            acc_x += strip_x[i, j]
            area[i, j] += acc
            mx[i, j] += acc_x
            my[i, j] += 0.5 * acc
    return area, mx, my
