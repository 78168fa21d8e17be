"""Faces between quadtree leaves, and the CSR stencil the kernels run on.

A face joins leaf ``a`` (west or south) to leaf ``b`` (east or north). On a level jump
the fine side has two faces of half length against one coarse cell; the two-point
flux across such a hanging face uses the distance between the centres' projections on
the face normal, ``3h/4`` for a fine cell of size ``h/2`` against one of size ``h``.
Faces are found from the leaves' sorted Morton keys alone (:func:`build_faces`).
"""

from dataclasses import dataclass

import numpy as np

from .morton import morton_key


@dataclass(frozen=True)
class Faces:
    """Face list: cells ``a``/``b``, ``length``, normal centre distance ``dist``,
    ``axis`` (0: normal along +x, 1: along +y)."""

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


def leaf_at(morton, fi, fj):
    """The leaf containing the finest-lattice cell ``(fi, fj)``: the leaves tile the box
    in Morton order, each covering the keys from its own on."""
    return np.searchsorted(morton, morton_key(fi, fj), side="right") - 1


def build_faces(level, i, j, morton, box, max_level):
    """List every face between leaves, each once, from the leaves' sorted Morton keys.

    Each leaf looks across each of its four sides at the finest-lattice cell next to its
    first corner there and finds the leaf holding it (:func:`leaf_at`). A neighbour of
    its own level gives a face, listed by the west or south cell; a coarser neighbour
    (one level up, the tree being 2:1 balanced) gives a hanging face of half the coarse
    length, listed by the fine cell; a finer neighbour lists the faces itself. Memory and
    time go with the number of leaves, not with the finest lattice.
    """
    h = 2.0 * box / np.left_shift(1, level)
    span = np.left_shift(1, max_level - level)
    n = 1 << max_level
    fi, fj = i * span, j * span  # the leaf's lower-left finest cell
    leaf = np.arange(level.size)
    a_list, b_list, len_list, dist_list, axis_list = [], [], [], [], []
    for axis in (0, 1):
        for sign in (1, -1):
            if axis == 0:
                ni, nj = (fi + span, fj) if sign == 1 else (fi - 1, fj)
            else:
                ni, nj = (fi, fj + span) if sign == 1 else (fi, fj - 1)
            inside = (ni >= 0) & (ni < n) & (nj >= 0) & (nj < n)
            c = leaf[inside]
            other = leaf_at(morton, ni[inside], nj[inside])
            jump = level[c] - level[other]
            if np.any(jump > 1):
                raise AssertionError("unbalanced quadtree: a face joins leaves two levels apart")
            same = (jump == 0) & (sign == 1)
            hanging = jump == 1
            for keep, length, dist in ((same, h[c], h[c]), (hanging, h[c], 1.5 * h[c])):
                west, east = (c[keep], other[keep]) if sign == 1 else (other[keep], c[keep])
                a_list.append(west)
                b_list.append(east)
                len_list.append(length[keep])
                dist_list.append(dist[keep])
                axis_list.append(np.full(west.size, axis, dtype=np.int8))
    return Faces(a=np.concatenate(a_list), b=np.concatenate(b_list),
                 length=np.concatenate(len_list), dist=np.concatenate(dist_list),
                 axis=np.concatenate(axis_list))


def build_stencil(faces, n_cells):
    """CSR pattern of the face graph plus the diagonal, columns sorted per row."""
    w = faces.transmissibility
    diag = np.arange(n_cells)
    rows = np.concatenate([faces.a, faces.b, diag])
    cols = np.concatenate([faces.b, faces.a, diag])
    weight = np.concatenate([w, w, np.zeros(n_cells)])
    order = np.lexsort((cols, rows))
    rows, cols, weight = rows[order], cols[order], weight[order]
    indptr = np.zeros(n_cells + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n_cells), out=indptr[1:])
    diag_pos = np.flatnonzero(rows == cols)
    return Stencil(indptr=indptr, indices=cols.astype(np.int64), weight=weight, diag=diag_pos)
