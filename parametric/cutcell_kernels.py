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


@jit
def cells(v, ox, oy, h, nx, ny, e, t0, t1, p0, p1, area, mx, my, ax, ay, normals, sliver):
    r"""The kept cells and their boundary pieces from the sub-segments, moments and
    apertures (see :func:`parametric.cutcell._cells`, the reference: the same steps,
    array by array). ``ax`` and ``ay`` are changed in place.

    Returns
    -------
    ki, kj, x, y, fraction, centroid, apertures, index, piece_cell, piece_edge,
    piece_length, piece_midpoint, piece_normal, piece_weights
    """
    m = e.size
    ci = np.empty(m, dtype=np.int64)
    cj = np.empty(m, dtype=np.int64)
    cut = np.zeros((nx, ny), dtype=np.bool_)
    for s in range(m):
        i = int(np.floor(0.5 * (p0[s, 0] + p1[s, 0])))
        j = int(np.floor(0.5 * (p0[s, 1] + p1[s, 1])))
        # a piece lying on a grid line goes to the cell on the polygon's side, and the
        # part of the face the half-open rule counted as open is boundary instead
        if (p0[s, 0] == p1[s, 0] and p0[s, 0] == np.floor(p0[s, 0])
                and normals[e[s], 0] > 0):
            i -= 1
            ax[i + 1, j] -= abs(p1[s, 1] - p0[s, 1])
        elif (p0[s, 1] == p1[s, 1] and p0[s, 1] == np.floor(p0[s, 1])
                and normals[e[s], 1] > 0):
            j -= 1
            ay[i, j + 1] -= abs(p1[s, 0] - p0[s, 0])
        ci[s], cj[s] = i, j
        cut[i, j] = True
    for i in range(nx + 1):
        for j in range(ny):
            ax[i, j] = min(max(ax[i, j], 0.0), 1.0)
    for i in range(nx):
        for j in range(ny + 1):
            ay[i, j] = min(max(ay[i, j], 0.0), 1.0)
    grid_fraction = np.empty((nx, ny))
    index = np.full((nx, ny), -1, dtype=np.int64)
    n = 0
    for i in range(nx):
        for j in range(ny):
            a = area[i, j] if cut[i, j] else np.rint(area[i, j])
            grid_fraction[i, j] = min(max(a, 0.0), 1.0)
            if grid_fraction[i, j] > 0.0:
                index[i, j] = n
                n += 1
    ki = np.empty(n, dtype=np.int64)
    kj = np.empty(n, dtype=np.int64)
    x = np.empty(n)
    y = np.empty(n)
    fraction = np.empty(n)
    centroid = np.empty((n, 2))
    apertures = np.empty((n, 4))
    for i in range(nx):
        for j in range(ny):
            c = index[i, j]
            if c < 0:
                continue
            ki[c], kj[c] = i, j
            x[c], y[c] = ox + (i + 0.5) * h, oy + (j + 0.5) * h
            fraction[c] = grid_fraction[i, j]
            if cut[i, j]:
                lx = min(max(mx[i, j] / area[i, j], 0.0), 1.0)
                ly = min(max(my[i, j] / area[i, j], 0.0), 1.0)
                centroid[c, 0], centroid[c, 1] = ox + h * (i + lx), oy + h * (j + ly)
            else:
                centroid[c, 0], centroid[c, 1] = x[c], y[c]
            # a face is open only between two kept cells
            apertures[c, 0] = ax[i, j] if i > 0 and index[i - 1, j] >= 0 else 0.0
            apertures[c, 1] = ax[i + 1, j] if i + 1 < nx and index[i + 1, j] >= 0 else 0.0
            apertures[c, 2] = ay[i, j] if j > 0 and index[i, j - 1] >= 0 else 0.0
            apertures[c, 3] = ay[i, j + 1] if j + 1 < ny and index[i, j + 1] >= 0 else 0.0
    # a piece whose cell has zero area (round-off at a corner) is dropped with it
    k = 0
    for s in range(m):
        if index[ci[s], cj[s]] >= 0:
            k += 1
    piece_cell = np.empty(k, dtype=np.int64)
    piece_edge = np.empty(k, dtype=np.int64)
    length = np.empty(k)
    mid = np.empty((k, 2))
    nu = np.empty((k, 2))
    weights = np.empty((k, 2))
    nv = v.shape[0]
    k = 0
    for s in range(m):
        c = index[ci[s], cj[s]]
        if c < 0:
            continue
        ed = e[s]
        b = ed + 1 if ed + 1 < nv else 0
        dx, dy = v[b, 0] - v[ed, 0], v[b, 1] - v[ed, 1]
        tm = 0.5 * (t0[s] + t1[s])
        piece_cell[k], piece_edge[k] = c, ed
        length[k] = (t1[s] - t0[s]) * np.hypot(dx, dy)
        mid[k, 0], mid[k, 1] = v[ed, 0] + tm * dx, v[ed, 1] + tm * dy
        nu[k, 0], nu[k, 1] = normals[ed, 0], normals[ed, 1]
        weights[k, 0], weights[k, 1] = 1.0 - tm, tm
        k += 1
    # a sliver's moments are lost to round-off: the centroid of its pieces instead
    total = np.zeros(n)
    sx = np.zeros(n)
    sy = np.zeros(n)
    for p in range(k):
        c = piece_cell[p]
        if fraction[c] < sliver:
            total[c] += length[p]
            sx[c] += length[p] * mid[p, 0]
            sy[c] += length[p] * mid[p, 1]
    for c in range(n):
        if fraction[c] < sliver:
            centroid[c, 0], centroid[c, 1] = sx[c] / total[c], sy[c] / total[c]
    return (ki, kj, x, y, fraction, centroid, apertures, index, piece_cell, piece_edge,
            length, mid, nu, weights)
