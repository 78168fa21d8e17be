r"""Compiled clipping of triangles to grid cells: :func:`clip_triangles` does, triangle by
triangle, what :func:`parametric.clip3d.clip_triangles` does batched in numpy (its
reference, tested against it in ``tests/test_bulk3d.py``), the same Sutherland–Hodgman
passes along :math:`x`, then :math:`y`, then :math:`z`, the same fan integrals, the pieces
in the same order.
"""

import numpy as np

from phasetumour.core.jit import jit

__all__ = ["clip_triangles"]


@jit
def _clip(src, n, axis, value, sign, dst):
    r"""Clip the polygon ``src[:n]`` to :math:`\pm(X_a - k) \ge 0` into ``dst``; its count."""
    m = 0
    for j in range(n):
        nj = j + 1 if j + 1 < n else 0
        dc = sign * (src[j, axis] - value)
        dn = sign * (src[nj, axis] - value)
        if dc >= 0:
            for a in range(3):
                dst[m, a] = src[j, a]
            m += 1
        if (dc >= 0) != (dn >= 0):
            t = dc / (dc - dn)
            for a in range(3):
                dst[m, a] = src[j, a] + t * (src[nj, a] - src[j, a])
            dst[m, axis] = value
            m += 1
    return m


@jit
def _range(poly, n, axis):
    lo, hi = poly[0, axis], poly[0, axis]
    for j in range(1, n):
        lo = min(lo, poly[j, axis])
        hi = max(hi, poly[j, axis])
    first = int(np.floor(lo))
    return first, max(int(np.ceil(hi)) - first, 1)


@jit
def _integrals(poly, n, out):
    """Area, first moments and second moments (per axis) of the convex polygon, by the
    fan from its vertex mean (as :func:`parametric.clip3d.polygon_integrals`)."""
    apex = np.zeros(3)
    for j in range(n):
        for a in range(3):
            apex[a] += poly[j, a]
    for a in range(3):
        apex[a] /= n
    out[:] = 0.0
    for j in range(n):
        nj = j + 1 if j + 1 < n else 0
        u0, u1, u2 = poly[j, 0] - apex[0], poly[j, 1] - apex[1], poly[j, 2] - apex[2]
        w0, w1, w2 = poly[nj, 0] - apex[0], poly[nj, 1] - apex[1], poly[nj, 2] - apex[2]
        c0, c1, c2 = u1 * w2 - u2 * w1, u2 * w0 - u0 * w2, u0 * w1 - u1 * w0
        tri = 0.5 * np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        out[0] += tri
        for a in range(3):
            p, q, r = poly[j, a], poly[nj, a], apex[a]
            out[1 + a] += tri * (p + q + r) / 3.0
            out[4 + a] += tri * (p * p + q * q + r * r + p * q + q * r + r * p) / 6.0


@jit
def clip_triangles(q, faces, tiny, offsets, triangle, cell, area, centroid, second,
                   vertices, count):
    """Fill the pieces of every triangle from ``offsets[t]`` on; unused slots keep
    ``count`` 0. Coordinates from each piece's cell corner, as in the reference."""
    a0 = np.empty((9, 3))
    a1 = np.empty((9, 3))
    b0 = np.empty((9, 3))
    b1 = np.empty((9, 3))
    c0 = np.empty((9, 3))
    c1 = np.empty((9, 3))
    tri = np.empty((3, 3))
    res = np.empty(7)
    for t in range(faces.shape[0]):
        s = offsets[t]
        for m in range(3):
            for a in range(3):
                tri[m, a] = q[faces[t, m], a]
        fx, nx = _range(tri, 3, 0)
        for i in range(fx, fx + nx):
            n = _clip(tri, 3, 0, float(i), 1.0, a0)
            n = _clip(a0, n, 0, i + 1.0, -1.0, a1)
            if n < 3:
                continue
            fy, ny = _range(a1, n, 1)
            for j in range(fy, fy + ny):
                m = _clip(a1, n, 1, float(j), 1.0, b0)
                m = _clip(b0, m, 1, j + 1.0, -1.0, b1)
                if m < 3:
                    continue
                fz, nz = _range(b1, m, 2)
                for k in range(fz, fz + nz):
                    r = _clip(b1, m, 2, float(k), 1.0, c0)
                    r = _clip(c0, r, 2, k + 1.0, -1.0, c1)
                    if r < 3:
                        continue
                    for p in range(r):
                        c1[p, 0] -= i
                        c1[p, 1] -= j
                        c1[p, 2] -= k
                    _integrals(c1, r, res)
                    if not res[0] > tiny:
                        continue
                    triangle[s] = t
                    cell[s, 0], cell[s, 1], cell[s, 2] = i, j, k
                    area[s] = res[0]
                    for a in range(3):
                        centroid[s, a] = res[1 + a] / res[0]
                        second[s, a] = res[4 + a]
                    for p in range(r):
                        for a in range(3):
                            vertices[s, p, a] = c1[p, a]
                    count[s] = r
                    s += 1
