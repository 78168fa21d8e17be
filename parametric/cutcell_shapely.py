r"""Reference cut-cell geometry by shapely clipping: readable, and 20 to 70 times slower
than the edge integrals of :mod:`parametric.cutcell`, which it is tested against.

A closed counter-clockwise polygon :math:`\Gamma` with vertices :math:`X_0, \dots, X_{N-1}`
bounds the domain :math:`\Omega`. A grid of square cells of side :math:`h` covers the
polygon's bounding box plus one cell on every side. For every cell :math:`C` that meets
:math:`\Omega` with positive area the geometry records

- its area fraction :math:`\theta_C = |\Omega \cap C| / h^2 \in (0, 1]`,
- the apertures of its four faces, :math:`a_F = |\Omega \cap F| / h \in [0, 1]`,
- the boundary pieces :math:`\Gamma \cap C`: every polygon edge clipped to the cell, with
  its length, midpoint, outward unit normal :math:`\nu`, the index :math:`e` of the edge and
  the barycentric weights :math:`(1 - t, t)` of the midpoint on it, so that data given at
  the vertices and linear along edges is
  :math:`g(\text{midpoint}) = (1 - t)\,g_e + t\,g_{e+1}`.

All clipping is done by shapely 2's vectorised GEOS functions (``shapely.box``,
``shapely.intersection``, ``shapely.area``, ``shapely.length``, ``shapely.centroid``,
``shapely.contains_xy``); nothing is clipped by hand:

- pieces: each edge, cut into sub-segments no longer than :math:`h`, is clipped against the
  few cells of each sub-segment's index bounding box (a per-edge cell walk);
- cut cells (those holding a piece): the polygon is clipped down a quadtree of tiles to
  each cut cell grown by :math:`h/2`, then to the cell itself (area, centroid); every clip
  works on a small local polygon, so the cost is O(N log N + cut cells), not O(N) per cell;
- faces of cut cells: the face segment clipped by its cell's grown tile, in whose interior
  it lies (a face lying *on* a clip boundary would make its length hinge on round-off);
- all other cells are wholly inside or outside: ``shapely.contains_xy`` at the centre.

Measured (disc of radius 1.5, 400 vertices, 2 busy cores): 35-50 ms at :math:`h = 0.05`
(2928 cells, 236 cut), 80-100 ms at :math:`h = 0.025` (11516 cells, 476 cut), most of it
in GEOS overlays. ``shapely.clip_by_rect`` was 3 times faster but its output is not
guaranteed valid, and the face clips need valid tiles.
"""

from __future__ import annotations

import numpy as np
import shapely

from .curve import edge_normals
from .cutcell import CutCells, validated

__all__ = ["cut_cells_shapely"]


def _box(i, j, origin, h):
    x0 = origin[0] + i * h
    y0 = origin[1] + j * h
    return shapely.box(x0, y0, x0 + h, y0 + h)


def _pieces(v, origin, h, shape):
    """Boundary pieces: every edge clipped to every cell it crosses (length > 0).

    Each edge is cut into sub-segments no longer than ``h``, each sub-segment is clipped
    against the (at most 3 x 3) cells of its index bounding box by ``shapely.intersection``,
    and the sub-pieces of one edge in one cell are joined again (the clip of a segment by a
    convex cell is one segment, so the join has the same midpoint and length).
    """
    n = v.shape[0]
    p0 = v
    dv = np.roll(v, -1, axis=0) - v
    m = np.maximum(1, np.ceil(np.hypot(dv[:, 0], dv[:, 1]) / h)).astype(np.int64)
    edge = np.repeat(np.arange(n), m)
    k = np.arange(edge.size) - np.repeat(np.cumsum(m) - m, m)
    sa = p0[edge] + (k / m[edge])[:, None] * dv[edge]
    sb = np.where((k + 1 == m[edge])[:, None], np.roll(v, -1, axis=0)[edge],
                  p0[edge] + ((k + 1) / m[edge])[:, None] * dv[edge])
    # Within 1e-9 h of a grid line a sub-segment also touches the cell across it.
    lo = np.floor((np.minimum(sa, sb) - origin) / h - 1e-9).astype(np.int64)
    hi = np.floor((np.maximum(sa, sb) - origin) / h + 1e-9).astype(np.int64)
    top = np.asarray(shape) - 1
    lo, hi = np.clip(lo, 0, top), np.clip(hi, 0, top)
    ni, nj = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
    count = ni * nj
    sub = np.repeat(np.arange(edge.size), count)
    k = np.arange(sub.size) - np.repeat(np.cumsum(count) - count, count)
    ci = lo[sub, 0] + k % ni[sub]
    cj = lo[sub, 1] + k // ni[sub]
    clipped = shapely.intersection(shapely.linestrings(np.stack([sa, sb], axis=1))[sub],
                                   _box(ci, cj, origin, h))
    keep = shapely.length(clipped) > 1e-12 * h
    sub, ci, cj, clipped = sub[keep], ci[keep], cj[keep], clipped[keep]
    coords, owner = shapely.get_coordinates(clipped, return_index=True)
    e = edge[sub]
    t = np.einsum("ij,ij->i", coords - p0[e[owner]], dv[e[owner]]) / np.einsum(
        "ij,ij->i", dv[e[owner]], dv[e[owner]])
    start = np.searchsorted(owner, np.arange(sub.size))
    t_lo = np.clip(np.minimum.reduceat(t, start), 0.0, 1.0)
    t_hi = np.clip(np.maximum.reduceat(t, start), 0.0, 1.0)
    nu = edge_normals(v)[e]
    # A piece along a grid line touches the cells on both sides (or, after round-off in
    # the cell boxes, only the wrong one): it belongs to the cell on the polygon's side.
    axis_aligned = np.any(np.abs(dv[e]) <= 1e-12 * np.abs(dv[e]).max(axis=1)[:, None], axis=1)
    mid = p0[e] + (0.5 * (t_lo + t_hi))[:, None] * dv[e]
    inward = np.floor((mid - 1e-9 * h * nu - origin) / h).astype(np.int64)
    ci = np.where(axis_aligned, inward[:, 0], ci)
    cj = np.where(axis_aligned, inward[:, 1], cj)
    # Join the sub-pieces of one (edge, cell): the t-range of all their end points.
    key = (e * shape[0] + ci) * shape[1] + cj
    key_u, first, group = np.unique(key, return_index=True, return_inverse=True)
    lo_u = np.full(key_u.size, np.inf)
    hi_u = np.full(key_u.size, -np.inf)
    np.minimum.at(lo_u, group, t_lo)
    np.maximum.at(hi_u, group, t_hi)
    e, ci, cj, nu = e[first], ci[first], cj[first], nu[first]
    length = (hi_u - lo_u) * np.hypot(dv[e, 0], dv[e, 1])
    tm = 0.5 * (lo_u + hi_u)
    mid = p0[e] + tm[:, None] * dv[e]
    keep = length > 1e-12 * h
    return (ci[keep], cj[keep], e[keep], length[keep], mid[keep], nu[keep],
            np.column_stack([1.0 - tm[keep], tm[keep]]))


def _clip_cells(polygon, ci, cj, origin, h, shape):
    """``polygon`` clipped to cells ``(ci, cj)`` grown by ``h / 2``, through a quadtree.

    Each level clips the previous level's pieces to the child tiles that hold cut cells,
    so every clip works on a small local polygon: O(N log N + cells) work instead of O(N)
    per cell. Every tile is grown by ``h / 2`` on each side (a child's grown tile lies in
    its parent's), so a cell's faces lie strictly inside its grown tile and cross the clip
    only where they cross the polygon itself: clipping a face that lies *on* a clip
    boundary would hinge on round-off.
    """
    levels = max(0, int(np.ceil(np.log2(max(shape)))))
    geoms = np.array([polygon])
    keys = np.zeros(1, dtype=np.int64)
    for level in range(1, levels + 1):
        side = 1 << (levels - level)
        child = np.unique((ci // side) * (1 << level) + cj // side)
        ti, tj = child // (1 << level), child % (1 << level)
        parent = np.searchsorted(keys, (ti // 2) * (1 << (level - 1)) + tj // 2)
        x0, y0 = origin[0] + (ti * side - 0.5) * h, origin[1] + (tj * side - 0.5) * h
        geoms = shapely.intersection(
            geoms[parent], shapely.box(x0, y0, x0 + (side + 1) * h, y0 + (side + 1) * h))
        keys = child
    return geoms[np.searchsorted(keys, ci * (1 << levels) + cj)]


def cut_cells_shapely(vertices, h):
    r"""The geometry of :func:`parametric.cutcell.cut_cells` (same parameters, result and
    errors), by clipping.

    Notes
    -----
    A face lying partly on the boundary and partly inside the polygon can come out a
    quarter or half of a face wrong. Away from such coincidences of edges and grid lines
    the result satisfies the divergence theorem cell by cell to round-off, as
    :func:`~parametric.cutcell.cut_cells`'s does everywhere.
    """
    v, h, origin, shape = validated(vertices, h)
    polygon = shapely.Polygon(v)
    shapely.prepare(polygon)
    nx, ny = shape

    ci, cj, edge, length, mid, nu, weights = _pieces(v, origin, h, shape)

    # Classify: cut cells by clipping, the rest by their centre.
    fraction = np.zeros(shape)
    cut = np.zeros(shape, dtype=bool)
    cut[ci, cj] = True
    cut_i, cut_j = np.nonzero(cut)
    grown = _clip_cells(polygon, cut_i, cut_j, origin, h, shape)
    clip = shapely.intersection(grown, _box(cut_i, cut_j, origin, h))
    fraction[cut_i, cut_j] = np.minimum(shapely.area(clip) / (h * h), 1.0)
    free_i, free_j = np.nonzero(~cut)
    inside = shapely.contains_xy(polygon, origin[0] + (free_i + 0.5) * h,
                                 origin[1] + (free_j + 0.5) * h)
    fraction[free_i[inside], free_j[inside]] = 1.0

    kept = fraction > 0.0
    index = np.full(shape, -1, dtype=np.int64)
    ki, kj = np.nonzero(kept)
    index[ki, kj] = np.arange(ki.size)
    # A piece whose cell clipped to zero area (round-off at a corner) is dropped with it.
    ok = kept[ci, cj]
    ci, cj, edge, length, mid, nu, weights = (a[ok] for a in (ci, cj, edge, length, mid, nu,
                                                              weights))
    x, y = origin[0] + (ki + 0.5) * h, origin[1] + (kj + 0.5) * h
    centroid = np.column_stack([x, y])
    has_area = fraction[cut_i, cut_j] > 0.0
    centroid[index[cut_i[has_area], cut_j[has_area]]] = shapely.get_coordinates(
        shapely.centroid(clip[has_area]))

    # Faces: ax[i, j] is x = o_x + i h between cells (i-1, j) and (i, j); ay likewise in y.
    # Uncut faces between kept cells are open (1); faces of cut cells are clipped by the
    # polygon piece of the cell's grown tile, which holds the face in its interior.
    pad = np.zeros((nx + 2, ny + 2), dtype=bool)
    pad[1:-1, 1:-1] = kept
    cut_no = np.full((nx + 2, ny + 2), -1, dtype=np.int64)
    cut_no[cut_i + 1, cut_j + 1] = np.arange(cut_i.size)
    ax = (pad[:-1, 1:-1] & pad[1:, 1:-1]).astype(float)
    ay = (pad[1:-1, :-1] & pad[1:-1, 1:]).astype(float)
    for ap, step in ((ax, (1, 0)), (ay, (0, 1))):
        # each open face next to a cut cell, once, with the tile of one of its cut cells
        hi = cut_no[1:-1 + step[0] or None, 1:-1 + step[1] or None]
        lo = cut_no[1 - step[0]:nx + 1, 1 - step[1]:ny + 1]
        fi, fj = np.nonzero((ap > 0) & ((hi >= 0) | (lo >= 0)))
        owner = np.where(hi[fi, fj] >= 0, hi[fi, fj], lo[fi, fj])
        start = np.column_stack([origin[0] + fi * h, origin[1] + fj * h])
        seg = shapely.linestrings(np.stack([start, start + h * np.array(step[::-1])], axis=1))
        ap[fi, fj] = np.minimum(shapely.length(shapely.intersection(grown[owner], seg)) / h, 1.0)
    apertures = np.column_stack([ax[ki, kj], ax[ki + 1, kj], ay[ki, kj], ay[ki, kj + 1]])

    return CutCells(
        h=h, origin=origin, shape=shape, i=ki, j=kj,
        x=x, y=y,
        fraction=fraction[ki, kj], centroid=centroid, apertures=apertures, index=index,
        piece_cell=index[ci, cj], piece_edge=edge, piece_length=length,
        piece_midpoint=mid, piece_normal=nu, piece_weights=weights, n_vertices=v.shape[0])
