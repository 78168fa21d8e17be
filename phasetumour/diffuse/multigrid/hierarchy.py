r"""A multigrid hierarchy from the quadtree itself: every coarsening merges each
complete family of four sibling cells into their parent.

Level :math:`\ell + 1` is level :math:`\ell` with every family whose four children
are cells of it replaced by the parent; a cell whose siblings are not all there stays.
The coarsening goes on down to ``max_coarse`` cells.
The interpolation :math:`P_\ell` is piecewise constant (a child takes its parent's
value), so it depends on the grid alone and lives as long as the grid does; the coarse
operators start from the Galerkin products

.. math::
    A_{\ell+1} = P_\ell^T A_\ell P_\ell, \qquad
    (A_{\ell+1})_{IJ} = \sum_{i \in I,\, j \in J} (A_\ell)_{ij},

a sum of fine entries into coarse ones along a map fixed with the grid, so refreshing
all of them is one pass over the stored entries of every level
(:func:`phasetumour.diffuse.multigrid.kernels.galerkin`; with the reciprocal diagonals and the
coarsest inverse about ten products of :math:`A_0` with a vector, measured by ``bench``).
For the two-point flux operator these
are the finite-volume operators of the coarser trees, each face carrying the summed
transmissibility of the fine faces it covers, and the sums of the Robin terms on the
diagonal: the aggregates are the cells of the coarser quadtree. Their flux part is then
scaled (``Multigrid.flux_scale``: a coarse face's centres are twice as far apart as the
fine ones it sums), with the row sums kept, in the same pass.

Gauss-Seidel visits the cells of each level colour by colour
(:mod:`phasetumour.grid.colouring`; red-black on a uniform patch), which smooths at least
as well as the lexicographic sweep, never stalls on the previous update, and leaves the
last colour's equations exactly satisfied after the forward sweep from zero, so the
residual is computed on the other colours only. Every level is stored renumbered colour
by colour, so the sweeps run in memory order; level 0's numbering differs from the grid's
by :attr:`TreeHierarchy.permutation`.

Rows that are the identity (cells with :math:`\varphi = -1` whose neighbours all have
:math:`\varphi = -1`, where :math:`u = 0`) are left out of the coarse levels: a coarse
cell is active when one of its children is.
"""

from dataclasses import dataclass

import numpy as np

from ...core.jit import jit, unsigned
from ...grid.colouring import greedy_colours, sweep_order
from .patterns import coarse_pattern, renumbered


@jit
def galerkin_entries(indptr, indices, aggregate, coarse_indptr, coarse_indices, out):
    """``out[k]``: the coarse stored entry ``(agg[r], agg[c])`` that fine entry ``k``
    ``(r, c)`` is summed into, found in the coarse row's few columns. False if one is
    missing."""
    for r in range(indptr.size - 1):
        R = aggregate[r]
        for k in range(unsigned(indptr[r]), unsigned(indptr[r + 1])):
            C = aggregate[unsigned(indices[k])]
            hit = False
            for m in range(unsigned(coarse_indptr[R]), unsigned(coarse_indptr[R + 1])):
                if coarse_indices[m] == C:
                    out[k] = m
                    hit = True
                    break
            if not hit:
                return False
    return True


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
    colour_ptr, colour_start : ndarray of int64
        Where each colour of each level starts: level ``l``'s colours are the cells
        between consecutive entries of ``colour_start[colour_ptr[l]:colour_ptr[l + 1]]``
        (the first is 0, the last the level's size).
    child_ptr, children : ndarray of int64
        The aggregates as lists, for a restriction that gathers: the cells of level
        ``l`` in coarse cell ``I`` of level ``l + 1`` are, in increasing order,
        ``children[cell_offset[l] + m]`` for ``m`` from ``child_ptr[q + I]`` to
        ``child_ptr[q + I + 1]``, with ``q = cell_offset[l + 1] - sizes[0] + l``.
    permutation : ndarray of int64
        Level 0's cells as grid cells: level-0 cell ``r`` is grid cell
        ``permutation[r]``.
    entry_permutation : ndarray of int64
        Level 0's stored entries as entries of the grid's stencil (CSR in grid order).
    level0_row, level0_entry : ndarray of int64
        The inverses of ``permutation`` and ``entry_permutation``: each grid cell's row
        and each stencil entry's stored entry on level 0, where an assembly in the grid's
        order writes level 0 directly.
    diagonal : ndarray of int64
        For every cell of every level, the position of its diagonal entry in the
        stored entries of all levels.
    """

    sizes: np.ndarray
    cell_offset: np.ndarray
    nnz_offset: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    aggregate: np.ndarray
    entry_map: np.ndarray
    colour_ptr: np.ndarray
    colour_start: np.ndarray
    child_ptr: np.ndarray
    children: np.ndarray
    permutation: np.ndarray
    entry_permutation: np.ndarray
    level0_row: np.ndarray
    level0_entry: np.ndarray
    diagonal: np.ndarray

    @property
    def n_levels(self):
        return self.sizes.size

    @property
    def last_colour(self):
        """Per level, the first cell of its last colour."""
        return self.colour_start[self.colour_ptr[1:] - 2]

    def level_pattern(self, level):
        """(indptr, indices) of one level, local to it."""
        c0 = self.cell_offset[level] + level
        n = self.sizes[level]
        indptr = self.indptr[c0:c0 + n + 1]
        return indptr, self.indices[self.nnz_offset[level]:self.nnz_offset[level + 1]]

    def level_aggregate(self, level):
        """Next-level cell of each cell of ``level`` (not for the last level)."""
        return self.aggregate[self.cell_offset[level]:self.cell_offset[level + 1]]


@jit
def _merge_families(level, position, size, aggregate, coarse_level, coarse_position):
    """Number the aggregates of :func:`_coarsen` from the runs of cells with one parent
    (``size`` cells of a level above 0 make a complete family); the number of coarse
    cells, or -1 if no family is complete."""
    n = level.size
    nc = 0
    merged = False
    i = 0
    while i < n:
        j = i + 1
        while j < n and level[j] == level[i]:
            same = True
            for p in position:
                if p[j] >> 1 != p[i] >> 1:
                    same = False
            if not same:
                break
            j += 1
        if j - i == size and level[i] > 0:
            merged = True
            for k in range(i, j):
                aggregate[k] = nc
            coarse_level[nc] = level[i] - 1
            for a in range(len(position)):
                coarse_position[a][nc] = position[a][i] >> 1
            nc += 1
        else:
            for k in range(i, j):
                aggregate[k] = nc
                coarse_level[nc] = level[k]
                for a in range(len(position)):
                    coarse_position[a][nc] = position[a][k]
                nc += 1
        i = j
    return nc if merged else -1


def _coarsen(level, position, max_coarse):
    """Aggregate index of every cell, or ``None`` when this level is the last.

    Every complete family (the 2^d sibling cells of one level) merges into its parent,
    at any depth; a cell whose siblings are not all cells of this level stays. Merging
    only the deepest families kept the coarser leaves on every level until theirs was
    the deepest: the levels then held 1.7-1.8 times the fine cells, against 1.4 now, and
    CG needed 23-24 iterations from zero to 1e-8 on the merging and epsilon = 0.01
    systems, against 22 now.

    The cells are in Morton order, so the 2^d cells of a complete family are one run
    of equal parents; a family with a deeper cell is broken by it and runs short. A new
    aggregate starts at every cell but the later members of a merged family; numbered
    by their first cell, the coarse level is in Morton order too. (A kernel walks the
    runs; ``tests/test_patterns.py`` holds the numpy version as the reference.)
    """
    n = level.size
    if n <= max_coarse or level.max() == 0:
        return None
    position = tuple(np.ascontiguousarray(p, dtype=np.int64) for p in position)
    aggregate = np.empty(n, dtype=np.int64)
    coarse_level = np.empty(n, dtype=np.int64)
    coarse_position = tuple(np.empty(n, dtype=np.int64) for _ in position)
    nc = _merge_families(np.ascontiguousarray(level, dtype=np.int64), position,
                         1 << len(position), aggregate, coarse_level, coarse_position)
    if nc < 0:
        return None
    return aggregate, coarse_level[:nc].copy(), tuple(p[:nc].copy() for p in coarse_position)


def build_hierarchy(grid, max_coarse=64):
    """The :class:`TreeHierarchy` of a :class:`~phasetumour.grid.Quadtree`.

    Each level is coarsened and coloured in Morton order (where greedy colouring is
    red-black), then stored renumbered colour by colour, so that a Gauss-Seidel sweep
    runs through the cells, their values and their matrix rows in memory order
    (measured at 22k cells: a sweep in 0.88 product times, against 1.39 through an
    index of the colour order).
    """
    st = grid.stencil
    n = grid.n_cells
    # every level's pattern in its Morton numbering (ip, ix) and renumbered colour by
    # colour (indptr, cols)
    ip, ix = st.indptr, st.indices
    level, position = grid.level, grid.position
    perm, starts = sweep_order(grid.colour)
    indptr, cols, entry_permutation, level0_row, diag = renumbered(ip, ix, perm)
    level0_entry = np.empty_like(entry_permutation)
    level0_entry[entry_permutation] = np.arange(entry_permutation.size)
    permutation = perm
    sizes, indptrs, indices, aggregates, maps = [n], [indptr], [cols], [], []
    diags, colour_starts, child_ptrs, children = [diag], [starts], [], []
    while True:
        coarse = _coarsen(level, position, max_coarse)
        if coarse is None:
            break
        aggregate, level, position = coarse
        nc = level.size
        ip_c, ix_c = coarse_pattern(ip, ix, aggregate, nc)  # of P^T A P
        colour_c = greedy_colours(ip_c, ix_c)
        perm_c, starts_c = sweep_order(colour_c)
        indptr_c, cols_c, _, new_c, diag_c = renumbered(ip_c, ix_c, perm_c)
        # the aggregates and the Galerkin map between the renumbered levels: fine entry
        # (r, c) is summed into coarse entry (agg[r], agg[c])
        agg = new_c[aggregate[perm]]
        entry = np.empty(cols.size, dtype=np.int64)
        if not galerkin_entries(indptr, cols, agg, indptr_c, cols_c, entry):
            raise AssertionError("a fine entry has no coarse entry to be summed into")
        aggregates.append(agg)
        children.append(np.argsort(agg, kind="stable").astype(np.int64))
        child_ptrs.append(np.concatenate([[0], np.cumsum(np.bincount(agg, minlength=nc))]))
        maps.append(entry)
        sizes.append(nc)
        indptrs.append(indptr_c)
        indices.append(cols_c)
        colour_starts.append(starts_c)
        diags.append(diag_c)
        ip, ix, perm, indptr, cols = ip_c, ix_c, perm_c, indptr_c, cols_c
    sizes = np.array(sizes, dtype=np.int64)
    nnz = np.array([ix.size for ix in indices], dtype=np.int64)
    empty = np.zeros(0, dtype=np.int64)
    nnz_offset = np.concatenate([[0], np.cumsum(nnz)]).astype(np.int64)
    # one diagonal entry per row (renumbered checks), in the entries of all levels
    diagonal = np.concatenate([offset + d for offset, d in zip(nnz_offset, diags)])
    return TreeHierarchy(
        sizes=sizes,
        cell_offset=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
        nnz_offset=nnz_offset,
        indptr=np.concatenate(indptrs),
        # 32-bit column indices: the cycle streams them, and they are half its traffic
        indices=np.concatenate(indices).astype(np.int32),
        aggregate=np.concatenate(aggregates) if aggregates else empty,
        entry_map=np.concatenate(maps) if maps else empty,
        colour_ptr=np.concatenate([[0], np.cumsum([c.size for c in colour_starts])]).astype(np.int64),
        colour_start=np.concatenate(colour_starts).astype(np.int64),
        child_ptr=np.concatenate(child_ptrs).astype(np.int64) if child_ptrs else empty,
        children=np.concatenate(children) if children else empty,
        permutation=permutation.astype(np.int64, copy=False),
        entry_permutation=entry_permutation,
        level0_row=level0_row,
        level0_entry=level0_entry,
        diagonal=diagonal)
