"""Corners and connectivity of the square (cubic) cells of a quadtree (octree) or of a
uniform grid: the meshes through which :mod:`.xdmf` shows cells given by centres and
sizes."""

import numpy as np

__all__ = ["cell_corners"]

#: Signs of the corners about a cell's centre, per dimension: counter-clockwise from the
#: lower left (XDMF's and VTK's quadrilateral), then in 3D the face z - h/2 that way and
#: the face z + h/2 above it (VTK_HEXAHEDRON: the first face's normal by the right-hand
#: rule points to the second, which XDMF's "Hexahedron" shares).
_CORNER_SIGNS = {
    2: np.array([[-1, 1, 1, -1], [-1, -1, 1, 1]]),
    3: np.array([[-1, 1, 1, -1, -1, 1, 1, -1], [-1, -1, 1, 1, -1, -1, 1, 1],
                 [-1, -1, -1, -1, 1, 1, 1, 1]]),
}


def cell_corners(*coordinates):
    """Corners and connectivity of square (cubic) cells on a dyadic lattice.

    Called ``cell_corners(x, y, h)`` in 2D and ``cell_corners(x, y, z, h)`` in 3D.

    Parameters
    ----------
    x, y[, z], h : ndarray, shape (n,)
        Centres and sizes of cells whose sizes are the smallest one times powers of two
        and whose corners lie on the lattice of the smallest size (a quadtree's or an
        octree's leaves, or cells of a uniform grid).

    Returns
    -------
    points : ndarray of float64, shape (m, d)
        Each corner once.
    corners : ndarray of int32, shape (n, 2**d)
        Indices into ``points`` of each cell's corners: in 2D counter-clockwise from
        lower left, in 3D in VTK's (and XDMF's) hexahedron order (:data:`_CORNER_SIGNS`).

    Raises
    ------
    ValueError
        When a corner is off the lattice.
    """
    *centres, h = (np.asarray(a, dtype=float) for a in coordinates)
    if len(centres) not in _CORNER_SIGNS:
        raise TypeError(f"cell_corners takes x, y[, z], h: got {len(coordinates)} arrays")
    signs = _CORNER_SIGNS[len(centres)]
    d, per_cell = signs.shape
    if h.size == 0:
        return np.empty((0, d)), np.empty((0, per_cell), dtype=np.int32)
    half = 0.5 * h
    unit = h.min()
    origin = [(c - half).min() for c in centres]
    # Corners as integers on the lattice, so that a corner shared by cells of different
    # sizes is one point whatever the round-off in the centres.
    lattice, off = [], 0.0
    for c, o, s in zip(centres, origin, signs):
        i = (c[:, None] + s * half[:, None] - o) / unit
        k = np.rint(i)
        off = max(off, np.abs(i - k).max())
        lattice.append(k.astype(np.int64).ravel())
    if off > 1e-6:
        raise ValueError("cell corners are not on the lattice of the smallest cell")
    key = lattice[0]
    for k in lattice[1:]:  # row-major: unique, whatever the order it gives
        key = key * (k.max() + 1) + k
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    # Numbered in the order the cells first reach them, so that neighbouring cells name
    # nearby points: quads then compress to two thirds of the size they have in key order,
    # hexahedra to 6.8 bytes a cell against 10.0 (docs/design.md §7.4).
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    reached = first[order]
    points = np.column_stack([o + unit * k[reached] for o, k in zip(origin, lattice)])
    return points, rank[inverse].reshape(-1, per_cell).astype(np.int32)
