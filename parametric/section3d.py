r"""Face apertures of a grid from the sections of a closed surface by the grid's planes.

In cell units, the plane :math:`X_a = k` cuts the body :math:`\Omega` in a 2D region
whose boundary is the union of the segments where the plane meets the triangles. The
aperture of the face :math:`(k, i_b, i_c)` is the area of that region in the unit square
:math:`[i_b, i_b + 1] \times [i_c, i_c + 1]`, computed as in :mod:`parametric.cutcell`:
with :math:`(b, c)` the next two axes in cyclic order, so that :math:`e_b \times e_c = e_a`
points at the viewer, the section's boundary runs counter-clockwise along
:math:`e_a \times \nu` (:math:`\nu` the triangle's outward normal), every segment is cut at
the lines :math:`X_b, X_c \in \mathbb{Z}`, and Green's theorem along the columns of the face
grid gives the areas,

.. math::
    |\Omega \cap F| = -\oint \bigl(\min(\max(Y, j), j + 1) - j\bigr)\,dX ,

a sub-segment adding :math:`-\int Y\,dX` (from its square's lower edge) to its own square
and :math:`-\int dX` to every square below it. No polygon has to be chained: the segments
are integrated one by one, and the segments of one plane need not be ordered.

A vertex on the plane counts as above it (a triangle meets plane :math:`k` when
:math:`\min X_a < k \le \max X_a`), so every segment is found once and the section is
that at :math:`k - 0`. A triangle lying in the plane gives no segment; its area is counted
open where the body lies below the plane, which :func:`parametric.cutcell3d.cut_cells`
takes back (the face is boundary there). The crossing of an edge is computed from its
lower-numbered vertex, so the two triangles sharing it agree bit for bit.
"""

from __future__ import annotations

import numpy as np

from .cutcell import split_segments

__all__ = ["sections", "face_areas", "apertures"]

#: Sub-segments shorter than this (in cells) are dropped.
TINY = 1e-13


def sections(q, faces, axis):
    r"""Segments where the planes :math:`X_a = k` meet the triangles, oriented.

    Returns
    -------
    plane : ndarray of int, shape (S,)
    p0, p1 : ndarray, shape (S, 2)
        End points in the plane's coordinates :math:`(X_b, X_c)`, running along
        :math:`e_a \times \nu`.
    """
    b, c = (axis + 1) % 3, (axis + 2) % 3
    s = q[faces, axis]
    lo = np.floor(s.min(axis=1)).astype(np.int64)
    n_planes = np.floor(s.max(axis=1)).astype(np.int64) - lo
    tri = np.repeat(np.arange(faces.shape[0]), n_planes)
    plane = lo[tri] + 1 + np.arange(tri.size) - np.repeat(np.cumsum(n_planes) - n_planes,
                                                          n_planes)
    points = []
    crossed = []
    for e0, e1 in ((0, 1), (1, 2), (2, 0)):
        va, vb = faces[tri, e0], faces[tri, e1]
        first, second = np.minimum(va, vb), np.maximum(va, vb)
        qa, qb = q[first], q[second]
        above_a, above_b = qa[:, axis] >= plane, qb[:, axis] >= plane
        cross = above_a != above_b
        denom = np.where(cross, qb[:, axis] - qa[:, axis], 1.0)
        t = np.where(cross, (plane - qa[:, axis]) / denom, 0.0)
        p = qa + t[:, None] * (qb - qa)
        points.append(p[:, [b, c]])
        crossed.append(cross)
    crossed = np.column_stack(crossed)
    pts = np.stack(points, axis=1)
    # exactly two of the three edges cross; take them in edge order
    order = np.argsort(~crossed, axis=1, kind="stable")[:, :2]
    p0 = np.take_along_axis(pts, order[:, :1, None], axis=1)[:, 0]
    p1 = np.take_along_axis(pts, order[:, 1:, None], axis=1)[:, 0]
    v = q[faces[tri]]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    along = np.column_stack([-normal[:, c], normal[:, b]])  # e_a x nu in (b, c)
    flip = np.einsum("ij,ij->i", p1 - p0, along) < 0
    p0[flip], p1[flip] = p1[flip].copy(), p0[flip].copy()
    return plane, p0, p1


def face_areas(plane, p0, p1, shape):
    r"""Green's theorem along the columns: the area inside the section in every face.

    Parameters
    ----------
    plane : ndarray of int
        The plane of each sub-segment.
    p0, p1 : ndarray, shape (S, 2)
        Sub-segments, each inside one square of its plane.
    shape : tuple of int
        ``(n_planes, n_b, n_c)``.
    """
    ib, ic = np.floor(0.5 * (p0 + p1)).astype(np.int64).T
    y0 = p0[:, 1] - ic
    dx, dy = p1[:, 0] - p0[:, 0], p1[:, 1] - p0[:, 1]
    size = shape[0] * shape[1] * shape[2]
    flat = (plane * shape[1] + ib) * shape[2] + ic
    area = np.bincount(flat, -dx * (y0 + 0.5 * dy), size).reshape(shape)
    below = ic > 0
    strip = np.bincount(flat[below] - 1, -dx[below], size).reshape(shape)
    return area + np.cumsum(strip[:, :, ::-1], axis=2)[:, :, ::-1]


def apertures(q, faces, shape):
    r"""Raw apertures of every grid face, one array per axis.

    Returns
    -------
    list of ndarray
        ``out[a][k, i_b, i_c]`` on the plane :math:`X_a = k`, of shape
        ``(n_a + 1, n_b, n_c)``, axes :math:`b, c` the next two after :math:`a` in cyclic
        order; the section at :math:`k - 0` (see the module notes).
    """
    out = []
    for axis in range(3):
        b, c = (axis + 1) % 3, (axis + 2) % 3
        plane, p0, p1 = sections(q, faces, axis)
        seg, _, _, a0, a1 = split_segments(p0, p1, TINY)
        out.append(face_areas(plane[seg], a0, a1, (shape[axis] + 1, shape[b], shape[c])))
    return out
