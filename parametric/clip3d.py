r"""The triangles of a closed surface clipped to the cells of a uniform grid.

In cell units (the grid's planes at the integers), every triangle is cut by
Sutherland–Hodgman against the slabs :math:`k \le X_a \le k + 1` of each axis in turn:
a triangle is repeated once per slab its extent spans, each copy clipped against the
slab's two planes, and the resulting convex polygons passed on to the next axis. A
polygon of :math:`K` vertices clipped by one plane has at most :math:`K + 1`, so the
pieces of a triangle have at most 9 vertices. :func:`clip_triangles_reference` batches
this in numpy over polygons of a fixed width, padded past each polygon's vertex count;
:func:`clip_triangles` runs the compiled kernel of :mod:`parametric.clip3d_kernels`, the
same steps triangle by triangle (measured in docs/design.md §6.8).

A vertex on a plane is inside both slabs it bounds, and the clipped coordinate is set
to the plane's integer exactly, so pieces of neighbouring cells share their edges bit
for bit. A triangle lying in a plane :math:`X_a = k` is kept in the slab above it only;
the piece then lies on a cell face, and :func:`parametric.cutcell3d.cut_cells` gives it to
the cell on the body's side.

For each piece the clipping returns its triangle, its cell (the slab of each axis), and,
in coordinates from that cell's lower corner, its area, centroid and the integrals
:math:`\int_p X_a^2\,dA` the cells' first moments need (the divergence theorem with the
field :math:`\tfrac12 X_a^2 e_a`), all exact for the planar polygon by its fan of
triangles. Local coordinates keep the moments' round-off that of the cell, not of the
grid's width.
"""

from __future__ import annotations

import numpy as np

from . import clip3d_kernels

__all__ = ["clip_triangles", "clip_triangles_reference", "clip_polygons", "polygon_integrals"]


def clip_polygons(poly, count, axis, value, sign):
    r"""Clip convex polygons to the half-space :math:`\pm(X_a - k) \ge 0`.

    Parameters
    ----------
    poly : ndarray, shape (N, K, 3)
        Vertices, the first ``count[n]`` of row ``n`` valid, in order around the polygon.
    count : ndarray of int, shape (N,)
    axis : int
    value : ndarray, shape (N,)
        The plane :math:`X_a = k` of each polygon.
    sign : float
        +1 keeps :math:`X_a \ge k`, -1 keeps :math:`X_a \le k`.

    Returns
    -------
    poly : ndarray, shape (N, K + 1, 3)
    count : ndarray of int, shape (N,)
        Fewer than three vertices where the polygon left the half-space.
    """
    n, k = poly.shape[:2]
    j = np.arange(k)
    valid = j[None, :] < count[:, None]
    nxt = np.where(j[None, :] + 1 < count[:, None], j[None, :] + 1, 0)
    cur = poly
    nex = np.take_along_axis(poly, nxt[:, :, None], axis=1)
    dc = sign * (cur[:, :, axis] - value[:, None])
    dn = sign * (nex[:, :, axis] - value[:, None])
    inside_c, inside_n = dc >= 0, dn >= 0
    # each input vertex gives itself if inside, then the crossing of its edge if the edge
    # leaves or enters: Sutherland-Hodgman, as slots 2j and 2j + 1
    cross = valid & (inside_c != inside_n)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(cross, dc / np.where(cross, dc - dn, 1.0), 0.0)
    point = cur + t[:, :, None] * (nex - cur)
    point[:, :, axis] = value[:, None]  # on the plane exactly: neighbours share the edge
    slots = np.empty((n, 2 * k, 3))
    slots[:, 0::2], slots[:, 1::2] = cur, point
    keep = np.empty((n, 2 * k), dtype=bool)
    keep[:, 0::2], keep[:, 1::2] = valid & inside_c, cross
    order = np.argsort(~keep, axis=1, kind="stable")[:, :k + 1]
    out = np.take_along_axis(slots, order[:, :, None], axis=1)
    return out, keep.sum(axis=1)


def _slabs(poly, count, axis):
    """Each polygon repeated once per slab of ``axis`` its extent spans, with the slab."""
    j = np.arange(poly.shape[1])
    valid = j[None, :] < count[:, None]
    coord = poly[:, :, axis]
    lo = np.floor(np.where(valid, coord, np.inf).min(axis=1)).astype(np.int64)
    hi = np.ceil(np.where(valid, coord, -np.inf).max(axis=1)).astype(np.int64)
    # a polygon in a plane X = k spans no slab; it goes to the slab above
    n_slabs = np.maximum(hi - lo, 1)
    rep = np.repeat(np.arange(poly.shape[0]), n_slabs)
    slab = lo[rep] + np.arange(rep.size) - np.repeat(np.cumsum(n_slabs) - n_slabs, n_slabs)
    return rep, slab


def polygon_integrals(poly, count):
    r"""Area, first and second moments of planar convex polygons, by their fans.

    Returns
    -------
    area : ndarray, shape (N,)
    first : ndarray, shape (N, 3)
        :math:`\int_p X\,dA`.
    second : ndarray, shape (N, 3)
        :math:`\int_p X_a^2\,dA` per axis: on a triangle :math:`(a, b, c)`,
        :math:`\tfrac{A}{6}(a^2 + b^2 + c^2 + ab + bc + ca)`.
    """
    n, k = poly.shape[:2]
    area = np.zeros(n)
    first = np.zeros((n, 3))
    second = np.zeros((n, 3))
    # the fan's apex at the polygon's vertex mean keeps the triangles' sizes (and the
    # round-off of the cross products) of the polygon's own size
    j = np.arange(k)
    valid = j[None, :] < count[:, None]
    apex = (poly * valid[:, :, None]).sum(axis=1) / np.maximum(count, 1)[:, None]
    for m in range(k):
        a = poly[:, m]
        b = np.take_along_axis(poly, np.where(m + 1 < count, m + 1, 0)[:, None, None]
                               .repeat(3, axis=2), axis=1)[:, 0]
        on = m < count
        tri = 0.5 * np.linalg.norm(np.cross(a - apex, b - apex), axis=1) * on
        area += tri
        first += tri[:, None] * (a + b + apex) / 3.0
        second += tri[:, None] * (a * a + b * b + apex * apex + a * b + b * apex
                                  + apex * a) / 6.0
    return area, first, second


def clip_triangles_reference(q, faces, tiny=1e-14):
    r"""The pieces of the triangles of ``q[faces]`` (cell units) in the grid's cells.

    Parameters
    ----------
    q : ndarray, shape (n, 3)
        Vertices in cell units.
    faces : ndarray of int, shape (m, 3)
    tiny : float
        Pieces of smaller area (cell units) are dropped: a triangle touching a plane at
        an edge or vertex leaves such empty ones.

    Returns
    -------
    dict
        ``triangle`` (index into ``faces``), ``cell`` (n_pieces, 3) the grid cell, and
        from its lower corner: ``area``, ``centroid`` (n_pieces, 3), ``second``
        (n_pieces, 3) :math:`\int_p X_a^2\,dA`, ``vertices`` (n_pieces, 9, 3) and
        ``count``, the pieces' polygons.
    """
    poly = np.zeros((faces.shape[0], 3, 3))
    poly[:] = q[faces]
    count = np.full(faces.shape[0], 3, dtype=np.int64)
    tri = np.arange(faces.shape[0])
    cell = np.zeros((faces.shape[0], 3), dtype=np.int64)
    for axis in range(3):
        rep, slab = _slabs(poly, count, axis)
        poly, count, tri, cell = poly[rep], count[rep], tri[rep], cell[rep]
        cell[:, axis] = slab
        poly, count = clip_polygons(poly, count, axis, slab.astype(float), 1.0)
        poly, count = clip_polygons(poly, count, axis, slab + 1.0, -1.0)
        keep = count >= 3
        poly, count, tri, cell = poly[keep], count[keep], tri[keep], cell[keep]
    # integers subtracted from floats within one unit of them: exact
    local = poly - cell[:, None, :]
    area, first, second = polygon_integrals(local, count)
    keep = area > tiny
    return {"triangle": tri[keep], "cell": cell[keep], "area": area[keep],
            "centroid": first[keep] / area[keep, None], "second": second[keep],
            "vertices": local[keep], "count": count[keep]}


def clip_triangles(q, faces, tiny=1e-14):
    """The pieces of :func:`clip_triangles_reference`, from the compiled kernel.

    The slots are allotted per triangle by the product of the slabs its bounding box
    spans along each axis (a bound: a clipped polygon spans no more slabs than its
    triangle), and the unused ones dropped.
    """
    q = np.ascontiguousarray(q, dtype=float)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    x = q[faces]
    lo, hi = np.floor(x.min(axis=1)), np.ceil(x.max(axis=1))
    bound = np.prod(np.maximum(hi - lo, 1).astype(np.int64), axis=1)
    offsets = np.concatenate([[0], np.cumsum(bound)])
    n = int(offsets[-1])
    out = {"triangle": np.zeros(n, np.int64), "cell": np.zeros((n, 3), np.int64),
           "area": np.zeros(n), "centroid": np.zeros((n, 3)), "second": np.zeros((n, 3)),
           "vertices": np.zeros((n, 9, 3)), "count": np.zeros(n, np.int64)}
    clip3d_kernels.clip_triangles(q, faces, float(tiny), offsets, out["triangle"],
                                  out["cell"], out["area"], out["centroid"], out["second"],
                                  out["vertices"], out["count"])
    used = out["count"] > 0
    return {key: value[used] for key, value in out.items()}
