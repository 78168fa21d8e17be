r"""A multigrid hierarchy from the quadtree itself: every coarsening merges each
complete family of four sibling cells into their parent.

Level :math:`\ell + 1` is level :math:`\ell` with every family whose four children
are cells of it replaced by the parent; a cell whose siblings are not all there stays.
The coarsening goes on down to ``max_coarse`` cells.
The interpolation :math:`P_\ell` is piecewise constant (a child takes its parent's
value), so it depends on the grid alone and lives as long as the grid does; the coarse
operators are the Galerkin products

.. math::
    A_{\ell+1} = P_\ell^T A_\ell P_\ell, \qquad
    (A_{\ell+1})_{IJ} = \sum_{i \in I,\, j \in J} (A_\ell)_{ij},

a sum of fine entries into coarse ones along a map fixed with the grid, so refreshing
all of them is one pass over the stored entries of every level
(:func:`phasetumour.diffuse.multigrid.kernels.galerkin`; with the reciprocal diagonals and the
coarsest inverse about ten products of :math:`A_0` with a vector, measured by ``bench``). For the two-point flux operator these
are the finite-volume operators of the coarser trees, each face carrying the summed
transmissibility of the fine faces it covers, and the sums of the Robin terms on the
diagonal: the aggregates are the cells of the coarser quadtree.

Gauss-Seidel visits the cells of each level colour by colour
(:mod:`phasetumour.grid.colouring`; red-black on a uniform patch), which smooths at least
as well as the lexicographic sweep, never stalls on the previous update, and leaves the
last colour's equations exactly satisfied after the forward sweep from zero, so the
residual is computed on the other colours only.

Rows that are the identity (cells with :math:`\varphi = -1` whose neighbours all have
:math:`\varphi = -1`, where :math:`u = 0`) are left out of the coarse levels: a coarse
cell is active when one of its children is.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ...grid.colouring import greedy_colours, sweep_order


@dataclass(frozen=True)
class TreeHierarchy:
    """Aggregates and Galerkin maps of every level, flattened for the kernels.

    Level arrays are concatenated; level ``l`` owns cells ``cell_offset[l]`` to
    ``cell_offset[l + 1]``, stored entries ``nnz_offset[l]`` to ``nnz_offset[l + 1]``
    and ``indptr`` positions ``cell_offset[l] + l`` onwards. Indices are local to a level.

    Attributes
    ----------
    sizes : ndarray of int64
        Cells per level, finest first.
    indptr, indices : ndarray of int64
        CSR pattern of every level (level 0 is the grid's stencil).
    aggregate : ndarray of int64
        For each cell of every level but the last, its cell on the next level.
    entry_map : ndarray of int64
        For each stored entry of every level but the last, the stored entry of the
        next level it is summed into.
    order : ndarray of int64
        For every level, its cells in the order of a forward Gauss-Seidel sweep (colour
        by colour).
    last_colour : ndarray of int64
        Per level, the position in its ``order`` where the last colour starts.
    """

    sizes: np.ndarray
    cell_offset: np.ndarray
    nnz_offset: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    aggregate: np.ndarray
    entry_map: np.ndarray
    order: np.ndarray
    last_colour: np.ndarray

    @property
    def n_levels(self):
        return self.sizes.size

    def level_pattern(self, level):
        """(indptr, indices) of one level, local to it."""
        c0 = self.cell_offset[level] + level
        n = self.sizes[level]
        indptr = self.indptr[c0:c0 + n + 1]
        return indptr, self.indices[self.nnz_offset[level]:self.nnz_offset[level + 1]]

    def level_order(self, level):
        """Forward sweep order of ``level``'s cells."""
        return self.order[self.cell_offset[level]:self.cell_offset[level + 1]]

    def level_aggregate(self, level):
        """Next-level cell of each cell of ``level`` (not for the last level)."""
        return self.aggregate[self.cell_offset[level]:self.cell_offset[level + 1]]


def _coarsen(level, i, j, max_coarse):
    """Aggregate index of every cell, or ``None`` when this level is the last.

    Every complete family (four sibling cells of one level) merges into its parent, at
    any depth; a cell whose siblings are not all cells of this level stays. Merging only
    the deepest families kept the coarser leaves on every level until theirs was the
    deepest: the levels then held 1.7-1.8 times the fine cells, against 1.4 now, and CG
    needed 23-24 iterations from zero to 1e-8 on the merging and epsilon = 0.01 systems,
    against 22 now.
    """
    n = level.size
    if n <= max_coarse or level.max() == 0:
        return None
    parent = ((level - 1) << 40) | ((i >> 1) << 20) | (j >> 1)
    _, family, members = np.unique(parent, return_inverse=True, return_counts=True)
    merge = (members[family] == 4) & (level > 0)
    if not merge.any():
        return None
    key_level = np.where(merge, level - 1, level)
    key_i = np.where(merge, i >> 1, i)
    key_j = np.where(merge, j >> 1, j)
    keys = (key_level << 40) | (key_i << 20) | key_j
    # Siblings are contiguous in Morton order; numbering the aggregates by their first
    # cell keeps the coarse levels in Morton order too.
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size)
    aggregate = rank[inverse]
    order = np.sort(first)
    return aggregate, key_level[order], key_i[order], key_j[order]


def build_hierarchy(grid, max_coarse=64):
    """The :class:`TreeHierarchy` of a :class:`~phasetumour.grid.Quadtree`."""
    st = grid.stencil
    n = grid.n_cells
    pattern = sp.csr_matrix((np.ones(st.indices.size), st.indices, st.indptr), shape=(n, n))
    level, i, j = grid.level, grid.i, grid.j
    sizes, indptrs, indices, aggregates, maps = [n], [st.indptr], [st.indices], [], []
    orders = [sweep_order(grid.colour)]
    while True:
        coarse = _coarsen(level, i, j, max_coarse)
        if coarse is None:
            break
        aggregate, level, i, j = coarse
        nc = level.size
        P = sp.csr_matrix((np.ones(aggregate.size), (np.arange(aggregate.size), aggregate)),
                          shape=(aggregate.size, nc))
        pattern_c = (P.T @ pattern @ P).tocsr()
        pattern_c.sort_indices()
        # Where each fine entry (r, c) lands: entry (agg[r], agg[c]) of the coarse pattern.
        rows = np.repeat(np.arange(pattern.shape[0]), np.diff(pattern.indptr))
        fine_keys = aggregate[rows] * nc + aggregate[pattern.indices]
        coarse_rows = np.repeat(np.arange(nc), np.diff(pattern_c.indptr))
        coarse_keys = coarse_rows * nc + pattern_c.indices
        entry = np.searchsorted(coarse_keys, fine_keys)
        assert np.array_equal(coarse_keys[entry], fine_keys)
        aggregates.append(aggregate)
        maps.append(entry.astype(np.int64))
        sizes.append(nc)
        indptrs.append(pattern_c.indptr.astype(np.int64))
        indices.append(pattern_c.indices.astype(np.int64))
        pattern = pattern_c
        orders.append(sweep_order(greedy_colours(pattern_c.indptr.astype(np.int64),
                                                 pattern_c.indices.astype(np.int64))))
    sizes = np.array(sizes, dtype=np.int64)
    nnz = np.array([ix.size for ix in indices], dtype=np.int64)
    empty = np.zeros(0, dtype=np.int64)
    return TreeHierarchy(
        sizes=sizes,
        cell_offset=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
        nnz_offset=np.concatenate([[0], np.cumsum(nnz)]).astype(np.int64),
        indptr=np.concatenate(indptrs).astype(np.int64),
        # 32-bit column indices: the cycle streams them, and they are half its traffic
        indices=np.concatenate(indices).astype(np.int32),
        aggregate=np.concatenate(aggregates) if aggregates else empty,
        entry_map=np.concatenate(maps) if maps else empty,
        order=np.concatenate([o for o, _ in orders]).astype(np.int64),
        last_colour=np.array([last for _, last in orders], dtype=np.int64))
