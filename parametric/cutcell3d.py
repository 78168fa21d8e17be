r"""Cut-cell geometry of a uniform Cartesian grid laid over a closed triangulated surface.

A closed, consistently oriented triangulated surface :math:`\Gamma` (outward normals,
counter-clockwise seen from outside) bounds the body :math:`\Omega`. A grid of cubes of
side :math:`h` covers the surface's bounding box plus one cell on every side. For every
cell :math:`C` meeting :math:`\Omega` with positive volume the geometry records

- its volume fraction :math:`\theta_C = |\Omega \cap C|/h^3` and the centroid of
  :math:`\Omega \cap C`,
- the apertures of its six faces, :math:`a_F = |\Omega \cap F|/h^2`, from the sections of
  the surface by the grid's planes (:mod:`parametric.section3d`, the 2D edge integrals
  of :mod:`parametric.cutcell` on every plane),
- the boundary pieces :math:`\Gamma \cap C`: the triangles clipped to the cell
  (:mod:`parametric.clip3d`), with area, centroid, outward unit normal, triangle and the
  barycentric weights of the centroid on it (data linear on the triangles is exact there).

Volumes and centroids follow from the divergence theorem on the closed boundary of
:math:`\Omega \cap C`, faces and pieces, in cell units from the cell's lower corner
:math:`X = 0` (where the faces :math:`X_a = 0` drop out):

.. math::
    \theta_C = \frac13 \Bigl(\sum_a a_{a+} + \sum_{p \subset C} |p|\,\bar X_p \cdot \nu_p\Bigr),
    \qquad
    \theta_C \bar X_{C,a} = \frac12 \Bigl(a_{a+} + \sum_{p \subset C} \nu_{p,a}
    \int_p X_a^2\,dA\Bigr),

with :math:`a_{a+}` the aperture of the upper face along axis :math:`a`; the fields
:math:`X/3` and :math:`\tfrac12 X_a^2 e_a` have divergence 1 and :math:`X_a`. The apertures
and the pieces come from two independent constructions; that they close,
:math:`\sum_a (a_{a+} - a_{a-})\,e_a + \sum_p |p|\,\nu_p = 0` on every cell, is the check
of ``tests/test_bulk3d.py``.

Vertices within ``SNAP`` cells of a grid plane are moved onto it (``v - origin`` is not
exact in binary). A piece lying in a grid plane belongs to the cell on the body's side,
and the sections' count of its area as open face is taken back, as in 2D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import clip3d, section3d
from .settings import MAX_CELLS_ACROSS

__all__ = ["CutCells3D", "cut_cells", "validated", "SNAP", "SLIVER"]

#: Vertices closer than this (in cells) to a grid plane are moved onto it.
SNAP = 1e-9

#: Cells of a smaller fraction take the area-weighted centroid of their pieces.
SLIVER = 1e-8


@dataclass
class CutCells3D:
    r"""Cells of a uniform grid that meet a triangulated body, and the boundary pieces.

    Cell :math:`(i, j, k)` is :math:`o + h\,([i, i+1] \times [j, j+1] \times [k, k+1])`;
    only cells with :math:`\theta > 0` are kept. Arrays indexed by cell have length
    ``n_cells``, arrays indexed by piece ``n_pieces``.

    Attributes
    ----------
    h : float
    origin : ndarray, shape (3,)
    shape : tuple of int
        ``(nx, ny, nz)``.
    ijk : ndarray of int, shape (n_cells, 3)
    centre : ndarray, shape (n_cells, 3)
        Centres of the whole cubes.
    fraction : ndarray
    centroid : ndarray, shape (n_cells, 3)
    apertures : ndarray, shape (n_cells, 6)
        Faces west, east, south, north, bottom, top (:math:`-x, +x, -y, +y, -z, +z`); a
        face whose other side is not a kept cell has aperture 0.
    index : ndarray of int, shape (nx, ny, nz)
        Kept-cell number, -1 where not kept.
    piece_cell, piece_triangle : ndarray of int
    piece_area : ndarray
    piece_centroid, piece_normal, piece_weights : ndarray, shape (n_pieces, 3)
    faces : ndarray of int, shape (m, 3)
        The triangles (for data at the vertices).
    n_vertices : int
    """

    h: float
    origin: np.ndarray
    shape: tuple
    ijk: np.ndarray
    centre: np.ndarray
    fraction: np.ndarray
    centroid: np.ndarray
    apertures: np.ndarray
    index: np.ndarray
    piece_cell: np.ndarray
    piece_triangle: np.ndarray
    piece_area: np.ndarray
    piece_centroid: np.ndarray
    piece_normal: np.ndarray
    piece_weights: np.ndarray
    faces: np.ndarray
    n_vertices: int

    @property
    def n_cells(self):
        return self.fraction.size

    @property
    def n_pieces(self):
        return self.piece_area.size

    def vertex_data_at_pieces(self, g):
        """Data ``g`` (one value per vertex, linear on triangles, or a constant) at the
        piece centroids."""
        g = np.broadcast_to(np.asarray(g, dtype=float), (self.n_vertices,))
        return np.einsum("ij,ij->i", self.piece_weights, g[self.faces[self.piece_triangle]])

    def face_pairs(self):
        """Faces between two kept cells with positive aperture, each once: the cells
        ``a``, ``b`` (``b`` the upper neighbour) and the aperture."""
        a, b, ap = [], [], []
        for axis in range(3):
            up = self.apertures[:, 2 * axis + 1] > 0
            cells = np.flatnonzero(up)
            nb = self.ijk[cells].copy()
            nb[:, axis] += 1
            a.append(cells)
            b.append(self.index[nb[:, 0], nb[:, 1], nb[:, 2]])
            ap.append(self.apertures[cells, 2 * axis + 1])
        return np.concatenate(a), np.concatenate(b), np.concatenate(ap)


def validated(vertices, faces, h):
    """Check a surface and a cell size; return them as arrays with the grid's placement.

    Raises
    ------
    ValueError
        For arrays of the wrong shape, ``h <= 0``, a surface that is not closed and
        consistently oriented (every directed edge once, with its reverse), negative
        enclosed volume (inward normals), or a grid over
        :data:`parametric.settings.MAX_CELLS_ACROSS` cells across.
    """
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
        raise ValueError("vertices must be (n, 3) and faces (m, 3) with m >= 4")
    if not np.issubdtype(f.dtype, np.integer) or f.min() < 0 or f.max() >= len(v):
        raise ValueError("faces must be integer indices into vertices")
    f = f.astype(np.int64)
    h = float(h)
    if not h > 0:
        raise ValueError(f"h must be positive, got {h}")
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    # closed and oriented: the directed edges are distinct and are their own reverses
    key = np.sort(edges[:, 0] * len(v) + edges[:, 1])
    back = np.sort(edges[:, 1] * len(v) + edges[:, 0])
    if np.any(key[1:] == key[:-1]) or not np.array_equal(key, back):
        raise ValueError("the surface is not closed and consistently oriented")
    if signed_volume(v, f) <= 0:
        raise ValueError("the surface encloses a negative volume: its normals point inward")
    origin = v.min(axis=0) - h
    across = (v.max(axis=0) - origin) / h
    if not np.all(across <= MAX_CELLS_ACROSS):
        raise ValueError(f"the surface spans {across.max():.4g} cells of size h = {h:g}, "
                         f"more than {MAX_CELLS_ACROSS}")
    shape = tuple(int(s) for s in np.ceil(across).astype(int) + 1)
    return v, f, h, origin, shape


def signed_volume(vertices, faces):
    r"""Volume of the polyhedron, :math:`\tfrac16\sum_T x_0 \cdot (x_1 \times x_2)`."""
    x = np.asarray(vertices, dtype=float)[faces]
    return float(np.einsum("ij,ij->i", x[:, 0], np.cross(x[:, 1], x[:, 2])).sum() / 6.0)


def _barycentric(q, faces, tri, point):
    """Barycentric weights of ``point`` (cell units) on triangles ``tri``."""
    a, b, c = (q[faces[tri, m]] for m in range(3))
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    wa = np.einsum("ij,ij->i", np.cross(b - point, c - point), n) / nn
    wb = np.einsum("ij,ij->i", np.cross(c - point, a - point), n) / nn
    return np.column_stack([wa, wb, 1.0 - wa - wb])


def cut_cells(vertices, faces, h):
    r"""Cut-cell geometry of a grid of size ``h`` laid over a closed triangulated body.

    Parameters
    ----------
    vertices : array_like, shape (n, 3)
    faces : array_like of int, shape (m, 3)
        Counter-clockwise seen from outside.
    h : float

    Returns
    -------
    CutCells3D
    """
    v, f, h, origin, shape = validated(vertices, faces, h)
    q = (v - origin) / h
    q = np.where(np.abs(q - np.rint(q)) < SNAP, np.rint(q), q)
    v = origin + h * q
    ax, ay, az = section3d.apertures(q, f, shape)
    raw = [ax, ay.transpose(2, 0, 1), az.transpose(1, 2, 0)]  # all indexed (x, y, z)

    pieces = clip3d.clip_triangles(q, f)
    tri, cell, area = pieces["triangle"], pieces["cell"].copy(), pieces["area"]
    cen, second = pieces["centroid"].copy(), pieces["second"].copy()
    tv = q[f]
    normal = np.cross(tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    nu = normal[tri]
    # A piece in a grid plane lies at X_a = 0 of the slab above; it goes to the cell on
    # the body's side, and where that is below, the section (at k - 0) counted its area
    # as open face: take it back.
    width = pieces["count"]
    valid = np.arange(9)[None, :] < width[:, None]
    for axis in range(3):
        coord = pieces["vertices"][:, :, axis]
        flat = np.where(valid, coord, 0.0).max(axis=1) == 0.0
        flat &= np.where(valid, coord, 1.0).min(axis=1) == 0.0
        down = flat & (nu[:, axis] > 0)
        i, j, k = cell[down].T
        np.subtract.at(raw[axis], (i, j, k), area[down])
        cell[down, axis] -= 1
        cen[down, axis] = 1.0
        second[down, axis] = area[down]

    nx, ny, nz = shape
    flat_cell = (cell[:, 0] * ny + cell[:, 1]) * nz + cell[:, 2]
    size = nx * ny * nz
    upper = [raw[0][1:], raw[1][:, 1:], raw[2][:, :, 1:]]
    xn = np.einsum("ij,ij->i", cen, nu) * area
    volume = (sum(upper) + np.bincount(flat_cell, xn, size).reshape(shape)) / 3.0
    moment = np.stack([0.5 * (upper[a] + np.bincount(flat_cell, nu[:, a] * second[:, a],
                                                    size).reshape(shape))
                       for a in range(3)], axis=-1)
    fraction = np.clip(volume, 0.0, 1.0)
    kept = fraction > 0.0
    index = np.full(shape, -1, dtype=np.int64)
    ijk = np.argwhere(kept)
    index[kept] = np.arange(ijk.shape[0])
    n = ijk.shape[0]
    frac = fraction[kept]
    local = moment[kept] / np.where(volume[kept] > 0, volume[kept], 1.0)[:, None]
    centroid = origin + h * (ijk + np.clip(local, 0.0, 1.0))

    ok = kept.ravel()[flat_cell]
    piece_cell = index.ravel()[flat_cell[ok]]
    tri, area, cen, nu, cell = tri[ok], area[ok], cen[ok], nu[ok], cell[ok]
    point = cell + cen
    sliver = np.flatnonzero(frac < SLIVER)
    w = np.bincount(piece_cell, area, n)
    # a sliver without pieces of positive area (a round-off volume where the surface
    # only touches the cell: seen at t = 9.6 of the oblate spheroid, h = 0.2) keeps its
    # moment centroid; the division gave NaN
    sliver = sliver[w[sliver] > 0]
    if sliver.size:
        # the moments of a sliver are lost to round-off; its pieces, which it hugs,
        # place it better
        for a in range(3):
            mean = np.bincount(piece_cell, area * point[:, a], n)
            centroid[sliver, a] = origin[a] + h * mean[sliver] / w[sliver]

    apertures = np.zeros((n, 6))
    for axis in range(3):
        # a face counts between two kept cells only; elsewhere the pieces carry the flux
        pad = np.zeros(tuple(s + 2 for s in shape), dtype=bool)
        pad[1:-1, 1:-1, 1:-1] = kept
        lo = [slice(1, -1)] * 3
        hi = [slice(1, -1)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        both = pad[tuple(lo)] & pad[tuple(hi)]
        face = np.clip(raw[axis], 0.0, 1.0) * both
        i, j, k = ijk.T
        up = ijk.copy()
        up[:, axis] += 1
        apertures[:, 2 * axis] = face[i, j, k]
        apertures[:, 2 * axis + 1] = face[up[:, 0], up[:, 1], up[:, 2]]

    return CutCells3D(h=h, origin=origin, shape=shape, ijk=ijk,
                      centre=origin + h * (ijk + 0.5), fraction=frac, centroid=centroid,
                      apertures=apertures, index=index, piece_cell=piece_cell,
                      piece_triangle=tri, piece_area=area * h * h,
                      piece_centroid=origin + h * point, piece_normal=nu,
                      piece_weights=_barycentric(q, f, tri, point), faces=f,
                      n_vertices=len(v))
