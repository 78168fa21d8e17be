"""Faces between tree leaves, and the CSR stencil the kernels run on.

A face joins leaf ``a`` (west, south or below) to leaf ``b`` (east, north or above). On a
level jump the fine side has two faces of half length (four of a quarter area in 3D)
against one coarse cell; the two-point
flux across such a hanging face uses the distance between the centres' projections on
the face normal, ``3h/4`` for a fine cell of size ``h/2`` against one of size ``h``.
Faces are found from the leaves' sorted Morton keys alone (:func:`build_faces`).
"""

from dataclasses import dataclass

import numpy as np

from ..core.jit import jit, unsigned
from .csr import sort_row
from .morton import morton_key


@dataclass(frozen=True)
class Faces:
    """Face list: cells ``a``/``b``, ``length`` (the face's measure: an area in 3D),
    normal centre distance ``dist``, ``axis`` (0, 1, 2: normal along +x, +y, +z)."""

    a: np.ndarray
    b: np.ndarray
    length: np.ndarray
    dist: np.ndarray
    axis: np.ndarray

    @property
    def transmissibility(self):
        """Two-point flux weight ``length / dist``."""
        return self.length / self.dist


@dataclass(frozen=True)
class Stencil:
    """CSR adjacency of the leaves including the diagonal (sorted columns).

    ``weight[k]`` is the face transmissibility of entry ``k`` (zero on the diagonal) and
    ``diag[i]`` the position of row ``i``'s diagonal entry.
    """

    indptr: np.ndarray
    indices: np.ndarray
    weight: np.ndarray
    diag: np.ndarray


def leaf_at(morton, *fine):
    """The leaf containing the finest-lattice cell ``fine`` (``(fi, fj)`` or
    ``(fi, fj, fk)``): the leaves tile the box in Morton order, each covering the keys
    from its own on."""
    return np.searchsorted(morton, morton_key(*fine), side="right") - 1


@jit
def _across(morton, level, max_level, dim, axis, sign, other):
    """``other[c]``: the leaf holding the finest cell across side ``(axis, sign)`` of
    leaf ``c`` next to its first corner, or -1 outside the box."""
    n = morton.size
    mask = np.uint64(0)  # the axis's bits of a finest-level key
    for t in range(max_level):
        mask |= np.uint64(1) << np.uint64(dim * t + axis)
    for c in range(n):
        key = np.uint64(morton[c])
        own = key & mask
        if sign == 1:
            # corner + span along the axis, added on the axis's bits (the others set, so
            # the carry runs through them); a carry out of the top wraps below ``own``
            span = np.uint64(1) << np.uint64(dim * (max_level - level[c]) + axis)
            moved = ((own | ~mask) + span) & mask
            if moved <= own:
                other[c] = -1
                continue
        else:
            if own == 0:
                other[c] = -1
                continue
            moved = (own - np.uint64(1)) & mask
        target = np.int64(moved | (key & ~mask))
        # the leaves tile the keys in order: a larger key lies after c, a smaller one
        # before; gallop from c, then bisect (neighbours are mostly near in Z-order)
        if sign == 1:
            lo, step = c, 1  # morton[lo] <= target
            hi = c + 1
            while hi < n and morton[unsigned(hi)] <= target:
                lo = hi
                step *= 2
                hi = c + step
            hi = min(hi, n)  # morton[hi] > target or hi == n
        else:
            hi, step = c, 1  # morton[hi] > target
            lo = c - 1
            while lo > 0 and morton[unsigned(lo)] > target:
                hi = lo
                step *= 2
                lo = max(c - step, 0)
            # morton[lo] <= target (morton[0] == 0)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if morton[unsigned(mid)] <= target:
                lo = mid
            else:
                hi = mid
        other[c] = lo


@jit
def _faces(morton, level, h, measure, max_level, dim, other, a, b, length, dist, axis_of):
    """Write the faces (:func:`build_faces`) into ``a``, ``b``, ... and return their
    number, or -1 if two leaves across a face are two levels apart."""
    n = morton.size
    m = 0
    for axis in range(dim):
        for sign in (1, -1):
            _across(morton, level, max_level, dim, axis, sign, other)
            for hanging in (False, True):
                if sign == -1 and not hanging:
                    continue  # a same-level face is listed from its lower cell
                for c in range(n):
                    o = other[c]
                    if o < 0:
                        continue
                    jump = level[c] - level[unsigned(o)]
                    if jump > 1:
                        return -1
                    if jump != (1 if hanging else 0):
                        continue
                    a[m], b[m] = (c, o) if sign == 1 else (o, c)
                    length[m] = measure[c]
                    dist[m] = 1.5 * h[c] if hanging else h[c]
                    axis_of[m] = axis
                    m += 1
    return m


def build_faces(level, position, morton, box, max_level):
    """List every face between leaves, each once, from the leaves' sorted Morton keys.

    Each leaf looks across each of its ``2 d`` sides at the finest-lattice cell next to
    its first corner there and finds the leaf holding it (:func:`leaf_at`, done by
    :func:`_across` with a search from the leaf itself). A neighbour of its own level
    gives a face, listed by the lower cell along the axis; a coarser neighbour (one
    level up, the tree being 2:1 balanced) gives a hanging face of the fine cell's
    size, listed by the fine cell; a finer neighbour lists the faces itself. A face's
    ``length`` is its measure: a length in 2D, an area (:math:`h^2`) in 3D. Memory and
    time go with the number of leaves, not with the finest lattice. The faces come
    axis by axis, side ``+`` then ``-``, same-level faces then hanging ones, each in
    leaf order (``tests/test_faces.py`` holds the numpy version as the reference).
    """
    dim = len(position)
    h = 2.0 * box / np.left_shift(1, level)
    measure = h ** (dim - 1)
    n = level.size
    most = 2 * dim * n  # a leaf lists at most one face a side
    a, b = np.empty(most, dtype=np.int64), np.empty(most, dtype=np.int64)
    length, dist = np.empty(most), np.empty(most)
    axis = np.empty(most, dtype=np.int8)
    m = _faces(np.ascontiguousarray(morton, dtype=np.int64),
               np.ascontiguousarray(level, dtype=np.int64), h, measure, max_level, dim,
               np.empty(n, dtype=np.int64), a, b, length, dist, axis)
    if m < 0:
        raise AssertionError("unbalanced tree: a face joins leaves two levels apart")
    return Faces(a=a[:m].copy(), b=b[:m].copy(), length=length[:m].copy(),
                 dist=dist[:m].copy(), axis=axis[:m].copy())


@jit
def _stencil(a, b, weight, indptr, indices, data, diag):
    """Fill the CSR rows (``indptr`` given): each face in both rows, the diagonal,
    columns sorted by insertion (rows have a few entries); ``diag``: where each row's
    diagonal ends up."""
    n = indptr.size - 1
    fill = indptr[:-1].copy()
    for f in range(a.size):
        r, col = a[f], b[f]
        q = fill[unsigned(r)]
        indices[unsigned(q)] = col
        data[unsigned(q)] = weight[f]
        fill[unsigned(r)] = q + 1
        q = fill[unsigned(col)]
        indices[unsigned(q)] = r
        data[unsigned(q)] = weight[f]
        fill[unsigned(col)] = q + 1
    for r in range(n):
        q = fill[r]
        indices[unsigned(q)] = r
        data[unsigned(q)] = 0.0
        start = indptr[r]
        sort_row(indices, data, start, indptr[r + 1])
        for k in range(start, indptr[r + 1]):
            if indices[unsigned(k)] == r:
                diag[r] = k


def build_stencil(faces, n_cells):
    """CSR pattern of the face graph plus the diagonal, columns sorted per row.

    Each row holds its faces and the diagonal, sorted by a kernel; the arrays of the
    scipy COO-to-CSR conversion it replaced (``tests/test_faces.py``), which took 17 ms
    of a 84k-cell regrid. No pair (row, column) occurs twice, so nothing is summed.
    """
    w = faces.transmissibility
    a = np.ascontiguousarray(faces.a, dtype=np.int64)
    b = np.ascontiguousarray(faces.b, dtype=np.int64)
    counts = np.bincount(a, minlength=n_cells) + np.bincount(b, minlength=n_cells) + 1
    indptr = np.zeros(n_cells + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    indices = np.empty(indptr[-1], dtype=np.int64)
    weight = np.empty(indptr[-1], dtype=np.float64)
    diag_pos = np.empty(n_cells, dtype=np.int64)
    _stencil(a, b, w, indptr, indices, weight, diag_pos)
    return Stencil(indptr=indptr, indices=indices, weight=weight, diag=diag_pos)
