"""Faces between quadtree leaves, and the CSR stencil the kernels run on.

A face joins leaf ``a`` (west or south) to leaf ``b`` (east or north). On a level jump
the fine side has two faces of half length against one coarse cell; the two-point
flux across such a hanging face uses the distance between the centres' projections on
the face normal, ``3h/4`` for a fine cell of size ``h/2`` against one of size ``h``.
"""

from dataclasses import dataclass

import numpy as np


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


def _lookup_tables(level, i, j, base_level, max_level):
    """Per level a dense map (i, j) -> leaf index, -1 for an internal node, -2 absent."""
    tables = {}
    for lev in range(base_level, max_level + 1):
        n = 1 << lev
        tables[lev] = np.full((n, n), -2, dtype=np.int64)
    leaf = np.arange(level.size)
    for lev in range(max_level, base_level - 1, -1):
        sel = level == lev
        tables[lev][i[sel], j[sel]] = leaf[sel]
        if lev > base_level:
            # Every node at this level makes its parent internal.
            half = (1 << lev) // 2
            parent = (tables[lev] != -2).reshape(half, 2, half, 2).any(axis=(1, 3))
            tables[lev - 1][parent] = -1
    return tables


def build_faces(level, i, j, box, base_level, max_level):
    """List every face between leaves, each once."""
    tables = _lookup_tables(level, i, j, base_level, max_level)
    h = 2.0 * box / np.left_shift(1, level)
    a_list, b_list, len_list, dist_list, axis_list = [], [], [], [], []

    def emit(a, b, length, dist, axis):
        a_list.append(a)
        b_list.append(b)
        len_list.append(length)
        dist_list.append(dist)
        axis_list.append(np.full(a.size, axis, dtype=np.int8))

    leaf = np.arange(level.size)
    for lev in range(base_level, max_level + 1):
        sel = level == lev
        if not sel.any():
            continue
        n = 1 << lev
        li, lj, idx, hl = i[sel], j[sel], leaf[sel], h[sel]
        table = tables[lev]
        for axis, (di, dj) in enumerate(((1, 0), (0, 1))):
            # Same-level and fine-side faces, looking east / north.
            ni, nj = li + di, lj + dj
            ok = (ni < n) & (nj < n)
            code = np.full(li.size, -2, dtype=np.int64)
            code[ok] = table[ni[ok], nj[ok]]
            same = code >= 0
            emit(idx[same], code[same], hl[same], hl[same], axis)
            for sign in (1, -1):
                # Coarse side of a level jump: the neighbour is split into children.
                ni, nj = li + sign * di, lj + sign * dj
                ok = (ni >= 0) & (nj >= 0) & (ni < n) & (nj < n)
                code = np.full(li.size, -2, dtype=np.int64)
                code[ok] = table[ni[ok], nj[ok]]
                split = code == -1
                if not split.any():
                    continue
                fine = tables[lev + 1]
                ci, cj = 2 * ni[split], 2 * nj[split]
                if sign == 1:
                    near = (ci, cj)  # west/south children touch the coarse cell
                else:
                    near = (ci + di, cj + dj)
                for t in (0, 1):
                    kids = fine[near[0] + t * dj, near[1] + t * di]
                    coarse = idx[split]
                    hh = hl[split]
                    if sign == 1:
                        emit(coarse, kids, hh / 2, 0.75 * hh, axis)
                    else:
                        emit(kids, coarse, hh / 2, 0.75 * hh, axis)
    faces = Faces(a=np.concatenate(a_list), b=np.concatenate(b_list),
                  length=np.concatenate(len_list), dist=np.concatenate(dist_list),
                  axis=np.concatenate(axis_list))
    if faces.a.size and (faces.a.min() < 0 or faces.b.min() < 0):
        raise AssertionError("unbalanced quadtree: a hanging face has no leaf")
    return faces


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
