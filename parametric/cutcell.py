r"""Cut-cell geometry of a uniform Cartesian grid laid over a polygon.

A closed counter-clockwise polygon :math:`\Gamma` with vertices :math:`X_0, \dots, X_{N-1}`
bounds the domain :math:`\Omega`. A grid of square cells of side :math:`h` covers the
polygon's bounding box plus one cell on every side. For every cell :math:`C` that meets
:math:`\Omega` with positive area the geometry records

- its area fraction :math:`\theta_C = |\Omega \cap C| / h^2 \in (0, 1]` and the centroid
  of :math:`\Omega \cap C`,
- the apertures of its four faces, :math:`a_F = |\Omega \cap F| / h \in [0, 1]`,
- the boundary pieces :math:`\Gamma \cap C`: every polygon edge clipped to the cell, with
  its length, midpoint, outward unit normal :math:`\nu`, the index :math:`e` of the edge and
  the barycentric weights :math:`(1 - t, t)` of the midpoint on it, so that data given at
  the vertices and linear along edges is
  :math:`g(\text{midpoint}) = (1 - t)\,g_e + t\,g_{e+1}`.

Nothing is clipped. Every edge is cut at the grid lines it crosses, and each sub-segment,
lying in one cell, contributes exact line integrals (in cell units, with
:math:`(X, Y)` measured from the cell's lower-left corner):

- areas and first moments by Green's theorem along the columns,

  .. math::

      |\Omega \cap C| = -\oint_{\partial\Omega} \bigl(\min(\max(y, y_0), y_1) - y_0\bigr)\,dx
      \quad\text{over } x \in [x_0, x_1],

  so a sub-segment adds :math:`-\int Y\,dX` to its own cell and :math:`-\int dX` to every
  cell below it in its column (a reversed cumulative sum); likewise
  :math:`-\int XY\,dX`, :math:`-\tfrac12\int Y^2\,dX` for the moments;
- apertures from the crossings of each grid line, :math:`|\Omega \cap F|` being the sum over
  the crossings above the face's lower end of :math:`\pm(\min(y_c, y_1) - y_0)`, with the sign
  of the boundary's direction (a top boundary runs in :math:`-x`). A crossing counts when
  the edge's ends lie on either side in the half-open sense (:math:`x < k` or not), so a
  vertex on a grid line is counted once.

Vertices within ``SNAP`` cells of a grid line are moved onto it first, so an edge meant to
lie on a grid line does (``v - origin`` is not exact in binary); everything is computed for
this snapped polygon. A sliver cell (fraction below ``SLIVER``) gets the centroid of its
boundary pieces: its moments are lost to round-off. A piece lying on a grid
line belongs to the cell on the polygon's side, and the half-open rule's count of that face
as open is taken back: it is boundary, not face.

The cost is O(N + cells). The sub-segments, apertures, moments and kept cells come
from the compiled kernels of :mod:`parametric.cutcell_kernels`; the numpy functions
``_split``, ``_apertures``, ``_moments`` and ``_cells`` here are their references. Measured by ``python -m
phasetumour bench --solver parametric`` (800-vertex star, three other runs on the
machine): 3.3 ms against 122 ms for the shapely clipping of
:func:`parametric.cutcell_shapely.cut_cells_shapely` at :math:`h = 0.05`, 10 against 193 ms
at :math:`h = 0.025`; 4 against 290 ms on the 792-vertex front of the alpha = 1,
gamma = 0.1 ellipse at t = 19 (before the kernels). The clipping is kept as
the readable reference: the two agree cell by cell to round-off (centroids of cells with a
fraction above ``SLIVER``), and on polygons with edges along grid lines this module
satisfies the divergence theorem on every cell where the clipping misses a quarter or half
of a face (tests/test_cutcell.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from . import cutcell_kernels as kernels
from .curve import edge_normals, shifted
from .settings import MAX_CELLS_ACROSS

__all__ = ["CutCells", "cut_cells", "validated"]

#: Sub-segments shorter than this (in cells) are dropped: the split of an edge at a grid
#: corner leaves a zero-length one.
TINY = 1e-12

#: Vertices closer than this (in cells) to a grid line are moved onto it, so that an edge
#: meant to lie on a grid line (v - origin is not exact in binary) is treated as lying on it.
SNAP = 1e-9

#: Cells with a smaller fraction take the centroid of their boundary pieces.
SLIVER = 1e-8


@dataclass
class CutCells:
    r"""Cells of a uniform grid that meet a polygon, and the boundary pieces inside them.

    Cell :math:`(i, j)` is :math:`[o_x + ih, o_x + (i+1)h] \times [o_y + jh, o_y + (j+1)h]`.
    Only cells with :math:`\theta > 0` are kept; arrays indexed by cell have length
    ``n_cells`` and arrays indexed by piece have length ``n_pieces``.

    Attributes
    ----------
    h : float
        Cell size.
    origin : ndarray, shape (2,)
        Lower-left corner :math:`(o_x, o_y)` of cell (0, 0).
    shape : tuple of int
        Grid size ``(nx, ny)``.
    i, j : ndarray of int
        Grid indices of the kept cells.
    x, y : ndarray
        Cell centres (of the whole square, even where it lies outside the polygon).
    fraction : ndarray
        Area fractions :math:`\theta_C`.
    centroid : ndarray, shape (n_cells, 2)
        Centroids of :math:`\Omega \cap C` (the centre for uncut cells).
    apertures : ndarray, shape (n_cells, 4)
        Apertures of the west, east, south and north faces. A face whose other side is not
        a kept cell has aperture 0 (the boundary pieces carry the flux there).
    index : ndarray of int, shape (nx, ny)
        Kept-cell number of grid cell (i, j), -1 where the cell is not kept.
    piece_cell, piece_edge : ndarray of int
        Cell and polygon edge of each boundary piece.
    piece_length : ndarray
    piece_midpoint, piece_normal : ndarray, shape (n_pieces, 2)
        Midpoint and outward unit normal :math:`\nu` of each piece.
    piece_weights : ndarray, shape (n_pieces, 2)
        Barycentric weights :math:`(1 - t, t)` of the midpoint on edge :math:`X_e X_{e+1}`.
    n_vertices : int
        Number of polygon vertices.
    """

    h: float
    origin: np.ndarray
    shape: tuple
    i: np.ndarray
    j: np.ndarray
    x: np.ndarray
    y: np.ndarray
    fraction: np.ndarray
    centroid: np.ndarray
    apertures: np.ndarray
    index: np.ndarray
    piece_cell: np.ndarray
    piece_edge: np.ndarray
    piece_length: np.ndarray
    piece_midpoint: np.ndarray
    piece_normal: np.ndarray
    piece_weights: np.ndarray
    n_vertices: int

    @property
    def n_cells(self):
        return self.i.size

    @property
    def n_pieces(self):
        return self.piece_cell.size

    def vertex_data_at_pieces(self, g):
        r"""Evaluate data ``g`` (one value per vertex, linear along edges, or a constant)
        at the piece midpoints: :math:`(1 - t)\,g_e + t\,g_{e+1}`."""
        g = np.broadcast_to(np.asarray(g, dtype=float), (self.n_vertices,))
        e = self.piece_edge
        return self.piece_weights[:, 0] * g[e] + self.piece_weights[:, 1] * g[(e + 1) % g.size]

    def faces(self):
        """Faces between two kept cells with positive aperture, each listed once.

        Returns
        -------
        a, b : ndarray of int
            The two cells (``b`` is the east or north neighbour of ``a``).
        aperture : ndarray
        """
        east, north = self.apertures[:, 1] > 0, self.apertures[:, 3] > 0
        a = np.concatenate([np.flatnonzero(east), np.flatnonzero(north)])
        b = np.concatenate([self.index[self.i[east] + 1, self.j[east]],
                            self.index[self.i[north], self.j[north] + 1]])
        return a, b, np.concatenate([self.apertures[east, 1], self.apertures[north, 3]])


def validated(vertices, h):
    """Check a polygon and a cell size; return them as arrays with the grid's placement.

    Returns
    -------
    v : ndarray, shape (N, 2)
    h : float
    origin : ndarray, shape (2,)
        Lower-left corner of cell (0, 0): one cell below the polygon's bounding box.
    shape : tuple of int
        ``(nx, ny)``, covering the bounding box plus one cell on every side.

    Raises
    ------
    ValueError
        For a polygon that is not simple or not counter-clockwise, ``h <= 0``, or a grid
        of more than :data:`parametric.settings.MAX_CELLS_ACROSS` cells across.
    """
    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3:
        raise ValueError("vertices must be an (N, 2) array with N >= 3")
    h = float(h)
    if not h > 0:
        raise ValueError(f"h must be positive, got {h}")
    polygon = shapely.Polygon(v)
    if not polygon.is_valid:
        raise ValueError("the polygon is not simple: " + shapely.is_valid_reason(polygon))
    if not shapely.is_ccw(polygon.exterior):
        raise ValueError("the polygon must be counter-clockwise")
    origin = v.min(axis=0) - h
    # past the int64 range the shape wrapped negative, and the kernels crashed the process
    across = (v.max(axis=0) - origin) / h
    if not np.all(across <= MAX_CELLS_ACROSS):
        raise ValueError(f"the polygon spans {across.max():.4g} cells of size h = {h:g}, "
                         f"more than {MAX_CELLS_ACROSS}")
    shape = tuple(int(s) for s in np.ceil(across).astype(int) + 1)
    return v, h, origin, shape


def _split(q):
    """Every edge of the polygon ``q`` (cell units) cut at the grid lines it crosses
    (:func:`split_segments` of its edges)."""
    return split_segments(q, shifted(q, -1))


def split_segments(a, b, tiny=TINY):
    """Every segment from ``a[i]`` to ``b[i]`` cut at the integer lines of both
    coordinates it crosses.

    Returns the segment, parameter range ``t0 < t1`` and end points ``P0, P1`` of each
    sub-segment longer than ``tiny``, in order along each segment. Points on a grid line
    get that line's coordinate exactly.
    """
    n = len(a)
    d = b - a
    edges, ts, points = [np.arange(n), np.arange(n)], [np.zeros(n), np.ones(n)], [a, b]
    for axis in (0, 1):
        lo, hi = np.minimum(a[:, axis], b[:, axis]), np.maximum(a[:, axis], b[:, axis])
        first = np.floor(lo).astype(np.int64) + 1           # lines strictly inside
        count = np.maximum(np.ceil(hi).astype(np.int64) - first, 0)
        e = np.repeat(np.arange(n), count)
        k = first[e] + np.arange(e.size) - np.repeat(np.cumsum(count) - count, count)
        t = (k - a[e, axis]) / d[e, axis]
        p = a[e] + t[:, None] * d[e]
        p[:, axis] = k
        edges.append(e)
        ts.append(t)
        points.append(p)
    e, t, p = np.concatenate(edges), np.concatenate(ts), np.concatenate(points)
    order = np.lexsort((t, e))
    e, t, p = e[order], t[order], p[order]
    same = e[1:] == e[:-1]
    e0, t0, t1, p0, p1 = e[:-1][same], t[:-1][same], t[1:][same], p[:-1][same], p[1:][same]
    keep = np.hypot(*(p1 - p0).T) > tiny
    return e0[keep], t0[keep], t1[keep], p0[keep], p1[keep]


def _crossings(q, axis):
    """Where the grid lines normal to ``axis`` cross the polygon (half-open rule).

    Returns the line ``k``, the cell ``r`` along the line, the offset ``s - r`` of the
    crossing in it and the sign: +1 where the polygon lies below (``axis = 0``) or to the
    left (``axis = 1``) of the crossing.
    """
    a, b = q, shifted(q, -1)
    lo, hi = np.minimum(a[:, axis], b[:, axis]), np.maximum(a[:, axis], b[:, axis])
    first = np.floor(lo).astype(np.int64) + 1
    count = np.floor(hi).astype(np.int64) - first + 1
    e = np.repeat(np.arange(len(q)), count)
    k = first[e] + np.arange(e.size) - np.repeat(np.cumsum(count) - count, count)
    other = 1 - axis
    d = b[e] - a[e]
    s = a[e, other] + (k - a[e, axis]) * d[:, other] / d[:, axis]
    r = np.floor(s).astype(np.int64)
    # a top boundary runs in -x; a right boundary runs in +y
    sign = np.where(d[:, axis] < 0, 1.0, -1.0) if axis == 0 else np.where(d[:, axis] > 0,
                                                                             1.0, -1.0)
    return k, r, s - r, sign


def _below(line, cell, value, shape):
    """``value`` summed into every cell before ``cell`` along ``line``: shape ``shape``."""
    inside = cell > 0
    out = np.bincount((line * shape[1] + cell - 1)[inside], value[inside],
                      shape[0] * shape[1]).reshape(shape)
    return np.cumsum(out[:, ::-1], axis=1)[:, ::-1]


def _apertures(q, shape):
    """Apertures of all grid faces: ``ax[k, j]`` on line x = k, ``ay[i, k]`` on y = k."""
    nx, ny = shape
    k, r, frac, sign = _crossings(q, 0)
    ax = np.bincount(k * ny + r, sign * frac, (nx + 1) * ny).reshape(nx + 1, ny)
    ax += _below(k, r, sign, (nx + 1, ny))
    k, c, frac, sign = _crossings(q, 1)
    ay = np.bincount(k * nx + c, sign * frac, (ny + 1) * nx).reshape(ny + 1, nx)
    ay += _below(k, c, sign, (ny + 1, nx))
    return ax, ay.T


def _moments(ci, cj, p0, p1, shape):
    r"""Area and first moments of :math:`\Omega \cap C` for every cell (cell units, from
    the cell's lower-left corner), from sub-segments ``p0 -> p1`` lying in cells ``(ci, cj)``.
    """
    X0, Y0 = p0[:, 0] - ci, p0[:, 1] - cj
    dX, dY = p1[:, 0] - p0[:, 0], p1[:, 1] - p0[:, 1]
    Y1 = Y0 + dY
    n = shape[0] * shape[1]
    flat = ci * shape[1] + cj
    local = [-dX * (Y0 + 0.5 * dY),
             -dX * (X0 * Y0 + 0.5 * (X0 * dY + Y0 * dX) + dX * dY / 3.0),
             -dX * (Y0 * Y0 + Y0 * Y1 + Y1 * Y1) / 6.0]
    area, mx, my = (np.bincount(flat, w, n).reshape(shape) for w in local)
    strip = _below(ci, cj, -dX, shape)
    area += strip
    mx += _below(ci, cj, -dX * (X0 + 0.5 * dX), shape)
    my += 0.5 * strip
    return area, mx, my


def cut_cells(vertices, h):
    r"""Cut-cell geometry of a grid of size ``h`` laid over a CCW polygon.

    Parameters
    ----------
    vertices : array_like, shape (N, 2)
        Polygon vertices, counter-clockwise, not repeated at the end, not self-intersecting.
    h : float
        Cell size.

    Returns
    -------
    CutCells

    Notes
    -----
    A piece lying exactly on a grid line is given to the cell on the polygon's side of it,
    so it is counted once; a face whose other side is not kept has aperture 0. Fractions,
    apertures and pieces satisfy the divergence theorem cell by cell to round-off:
    :math:`\theta_C h^2 = \tfrac{h^2}{2}(a_W + a_E) + \sum_p |p|\,(x_p - x_C)\,\nu_{p,x}`.

    Raises
    ------
    ValueError
        For a polygon that is not simple or not counter-clockwise, ``h <= 0``, or a grid
        of more than :data:`parametric.settings.MAX_CELLS_ACROSS` cells across.
    """
    v, h, origin, shape = validated(vertices, h)
    nx, ny = shape
    q = (v - origin) / h
    q = np.where(np.abs(q - np.rint(q)) < SNAP, np.rint(q), q)
    v = origin + h * q  # the geometry is that of the snapped polygon
    e, t0, t1, p0, p1 = kernels.split(q, TINY)
    ci, cj = np.floor(0.5 * (p0 + p1)).astype(np.int64).T
    area, mx, my = kernels.moments(ci, cj, p0, p1, nx, ny)
    ax, ay = kernels.apertures(q, nx, ny)
    fields = kernels.cells(v, float(origin[0]), float(origin[1]), h, nx, ny, e, t0, t1, p0,
                           p1, area, mx, my, ax, ay, edge_normals(v), SLIVER)
    return CutCells(h=h, origin=origin, shape=shape, n_vertices=len(v),
                    **dict(zip(FIELDS, fields)))


#: The fields of :class:`CutCells` that :func:`_cells` and :func:`kernels.cells` return.
FIELDS = ("i", "j", "x", "y", "fraction", "centroid", "apertures", "index", "piece_cell",
          "piece_edge", "piece_length", "piece_midpoint", "piece_normal", "piece_weights")


def _cells(v, origin, h, shape, e, t0, t1, p0, p1, area, mx, my, ax, ay, normals):
    """The kept cells and their boundary pieces from the sub-segments, the moments and the
    apertures (``ax``, ``ay`` changed in place), in the order of :data:`FIELDS`: the
    reference of :func:`parametric.cutcell_kernels.cells`."""
    nx, ny = shape
    ci, cj = np.floor(0.5 * (p0 + p1)).astype(np.int64).T
    # A piece lying on a grid line goes to the cell on the polygon's side.
    nu = normals[e]
    on_x = (p0[:, 0] == p1[:, 0]) & (p0[:, 0] == np.floor(p0[:, 0])) & (nu[:, 0] > 0)
    on_y = (p0[:, 1] == p1[:, 1]) & (p0[:, 1] == np.floor(p0[:, 1])) & (nu[:, 1] > 0)
    ci, cj = ci - on_x, cj - on_y
    # The half-open rule counts a face piece lying on the boundary as open where the
    # polygon lies below (left of) it; that part of the face is the boundary piece instead.
    span = np.abs(p1 - p0)
    np.subtract.at(ax, (ci[on_x] + 1, cj[on_x]), span[on_x, 1])
    np.subtract.at(ay, (ci[on_y], cj[on_y] + 1), span[on_y, 0])
    ax, ay = np.clip(ax, 0.0, 1.0), np.clip(ay, 0.0, 1.0)

    cut = np.zeros(shape, dtype=bool)
    cut[ci, cj] = True
    fraction = np.where(cut, np.clip(area, 0.0, 1.0), np.clip(np.rint(area), 0.0, 1.0))
    kept = fraction > 0.0
    index = np.full(shape, -1, dtype=np.int64)
    ki, kj = np.nonzero(kept)
    index[ki, kj] = np.arange(ki.size)
    # A piece whose cell has zero area (round-off at a corner) is dropped with it.
    ok = kept[ci, cj]
    e, t0, t1, nu, ci, cj = e[ok], t0[ok], t1[ok], nu[ok], ci[ok], cj[ok]
    tm = 0.5 * (t0 + t1)
    dv = shifted(v, -1) - v
    length = (t1 - t0) * np.hypot(dv[e, 0], dv[e, 1])

    x, y = origin[0] + (ki + 0.5) * h, origin[1] + (kj + 0.5) * h
    centroid = np.column_stack([x, y])
    c = cut[ki, kj]
    a = area[ki[c], kj[c]]
    local = np.column_stack([mx[ki[c], kj[c]], my[ki[c], kj[c]]]) / a[:, None]
    centroid[c] = origin + h * (np.column_stack([ki[c], kj[c]]) + np.clip(local, 0.0, 1.0))
    # The moments of a sliver are differences of column sums: below SLIVER its centroid
    # is lost to round-off, and the boundary pieces, which it hugs, place it better.
    piece_cell = index[ci, cj]
    mid = v[e] + tm[:, None] * dv[e]
    sliver = np.flatnonzero(fraction[ki, kj] < SLIVER)
    if sliver.size:
        weight = np.bincount(piece_cell, length, ki.size)
        for axis in (0, 1):
            mean = np.bincount(piece_cell, length * mid[:, axis], ki.size)
            centroid[sliver, axis] = mean[sliver] / weight[sliver]

    pad = np.zeros((nx + 2, ny + 2), dtype=bool)
    pad[1:-1, 1:-1] = kept
    ax *= pad[:-1, 1:-1] & pad[1:, 1:-1]
    ay *= pad[1:-1, :-1] & pad[1:-1, 1:]
    apertures = np.column_stack([ax[ki, kj], ax[ki + 1, kj], ay[ki, kj], ay[ki, kj + 1]])

    return (ki, kj, x, y, fraction[ki, kj], centroid, apertures, index, piece_cell, e, length,
            mid, nu, np.column_stack([1.0 - tm, tm]))
