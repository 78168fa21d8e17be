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
import scipy.sparse as sp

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


def build_faces(level, position, morton, box, max_level):
    """List every face between leaves, each once, from the leaves' sorted Morton keys.

    Each leaf looks across each of its ``2 d`` sides at the finest-lattice cell next to
    its first corner there and finds the leaf holding it (:func:`leaf_at`). A neighbour
    of its own level gives a face, listed by the lower cell along the axis; a coarser
    neighbour (one level up, the tree being 2:1 balanced) gives a hanging face of the
    fine cell's size, listed by the fine cell; a finer neighbour lists the faces itself.
    A face's ``length`` is its measure: a length in 2D, an area (:math:`h^2`) in 3D.
    Memory and time go with the number of leaves, not with the finest lattice.
    """
    dim = len(position)
    h = 2.0 * box / np.left_shift(1, level)
    span = np.left_shift(1, max_level - level)
    n = 1 << max_level
    corner = tuple(p * span for p in position)  # the leaf's lowest finest cell
    leaf = np.arange(level.size)
    measure = h ** (dim - 1)
    a_list, b_list, len_list, dist_list, axis_list = [], [], [], [], []
    for axis in range(dim):
        for sign in (1, -1):
            step = span if sign == 1 else -1
            across = tuple(c + step if a == axis else c for a, c in enumerate(corner))
            inside = (across[axis] >= 0) & (across[axis] < n)
            c = leaf[inside]
            other = leaf_at(morton, *(q[inside] for q in across))
            jump = level[c] - level[other]
            if np.any(jump > 1):
                raise AssertionError("unbalanced tree: a face joins leaves two levels apart")
            same = (jump == 0) & (sign == 1)
            hanging = jump == 1
            for keep, dist in ((same, h[c]), (hanging, 1.5 * h[c])):
                lower, upper = (c[keep], other[keep]) if sign == 1 else (other[keep], c[keep])
                a_list.append(lower)
                b_list.append(upper)
                len_list.append(measure[c][keep])
                dist_list.append(dist[keep])
                axis_list.append(np.full(lower.size, axis, dtype=np.int8))
    return Faces(a=np.concatenate(a_list), b=np.concatenate(b_list),
                 length=np.concatenate(len_list), dist=np.concatenate(dist_list),
                 axis=np.concatenate(axis_list))


def build_stencil(faces, n_cells):
    """CSR pattern of the face graph plus the diagonal, columns sorted per row.

    scipy's COO-to-CSR conversion buckets the entries by row in one pass and then sorts
    each short row: 0.8 s on a 2-million-leaf octree, where a lexicographic sort of all its
    entries took 1.7 s (the same arrays). No pair (row, column) occurs
    twice, so nothing is summed.
    """
    w = faces.transmissibility
    diag = np.arange(n_cells)
    rows = np.concatenate([faces.a, faces.b, diag])
    cols = np.concatenate([faces.b, faces.a, diag])
    weight = np.concatenate([w, w, np.zeros(n_cells)])
    csr = sp.coo_matrix((weight, (rows, cols)), shape=(n_cells, n_cells)).tocsr()
    csr.sort_indices()
    indptr = csr.indptr.astype(np.int64)
    indices = csr.indices.astype(np.int64)
    row_of = np.repeat(np.arange(n_cells), np.diff(indptr))
    diag_pos = np.flatnonzero(indices == row_of)
    return Stencil(indptr=indptr, indices=indices, weight=csr.data, diag=diag_pos)
