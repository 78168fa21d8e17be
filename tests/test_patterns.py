"""The hierarchy's pattern kernels against the scipy products they replaced: the same
arrays, to the index and the dtype."""

import numpy as np
import pytest
import scipy.sparse as sp

from phasetumour.diffuse.multigrid.hierarchy import _coarsen
from phasetumour.diffuse.multigrid.patterns import coarse_pattern, renumbered
from phasetumour.grid.refinement import Levels, grid_for_shape
from phasetumour.grid.tree import build_tree


def reference_renumbered(pattern, perm):
    """scipy's permutation, the entries carrying their old positions (exact in floats)."""
    n = pattern.shape[0]
    new = np.empty(n, dtype=np.int64)
    new[perm] = np.arange(n)
    numbered = sp.csr_matrix((np.arange(pattern.nnz, dtype=np.float64), pattern.indices,
                              pattern.indptr), shape=pattern.shape)
    permuted = numbered[perm][:, perm].tocsr()
    permuted.sort_indices()
    return (permuted.indptr.astype(np.int64), permuted.indices.astype(np.int64),
            permuted.data.astype(np.int64), new)


def reference_coarse_pattern(pattern, aggregate, n_coarse):
    P = sp.csr_matrix((np.ones(aggregate.size), (np.arange(aggregate.size), aggregate)),
                      shape=(aggregate.size, n_coarse))
    coarse = (P.T @ pattern @ P).tocsr()
    coarse.sort_indices()
    return coarse.indptr.astype(np.int64), coarse.indices.astype(np.int64)


def reference_coarsen(level, position, max_coarse):
    """The numpy version of _coarsen: runs of equal packed parent keys."""
    n = level.size
    if n <= max_coarse or level.max() == 0:
        return None
    parent = level - 1
    for p in position:
        parent = (parent << 16) | (p >> 1)
    start = np.flatnonzero(np.concatenate(([True], parent[1:] != parent[:-1])))
    length = np.diff(np.append(start, n))
    family = np.repeat(length, length)
    merge = (family == 1 << len(position)) & (level > 0)
    if not merge.any():
        return None
    first = np.ones(n, dtype=bool)
    first[1:] = ~(merge[1:] & (parent[1:] == parent[:-1]))
    aggregate = np.cumsum(first) - 1
    order = np.flatnonzero(first)
    key_level = np.where(merge, level - 1, level)
    return aggregate, key_level[order], tuple(np.where(merge, p >> 1, p)[order]
                                              for p in position)


def grids():
    yield grid_for_shape(Levels.from_sizes(2.0, 0.03, 0.1, 0.5),
                         lambda x, y: 1.0 - np.hypot(x / 1.3, y), 0.15)

    def shell(centre, h, level):
        r = np.sqrt(sum(c * c for c in centre))
        return np.abs(r - 0.6) < 0.05 + h * np.sqrt(3) / 2
    yield build_tree(1.0, 1, 6, shell, dim=3)


@pytest.mark.parametrize("grid", list(grids()), ids=["quadtree", "octree"])
def test_pattern_kernels_give_the_scipy_products_on_every_level(grid):
    rng = np.random.default_rng(3)
    st = grid.stencil
    ip, ix = st.indptr, st.indices
    level, position = grid.level, grid.position
    levels = 0
    while True:
        n = ip.size - 1
        pattern = sp.csr_matrix((np.ones(ix.size), ix, ip), shape=(n, n))
        perm = rng.permutation(n)
        ours = renumbered(ip, ix, perm)
        for mine, theirs in zip(ours, reference_renumbered(pattern, perm)):
            assert mine.dtype == theirs.dtype and np.array_equal(mine, theirs)
        rows = np.repeat(np.arange(n), np.diff(ours[0]))
        assert np.array_equal(ours[4], np.flatnonzero(ours[1] == rows))  # the diagonals
        coarse = _coarsen(level, position, 8)
        expected = reference_coarsen(level, position, 8)
        assert (coarse is None) == (expected is None)
        if coarse is None:
            break
        for ours, theirs in zip((coarse[0], coarse[1], *coarse[2]),
                                (expected[0], expected[1], *expected[2])):
            assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
        aggregate, level, position = coarse
        ip, ix = coarse_pattern(ip, ix, aggregate, level.size)
        expected = reference_coarse_pattern(pattern, aggregate, level.size)
        for ours, theirs in zip((ip, ix), expected):
            assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
        levels += 1
    assert levels >= 3


def test_coarse_pattern_wants_aggregates_in_the_order_of_their_cells():
    ip, ix = np.array([0, 1, 2, 3]), np.array([0, 1, 2])
    with pytest.raises(ValueError):
        coarse_pattern(ip, ix, np.array([1, 0, 1]), 2)
    with pytest.raises(ValueError):
        coarse_pattern(ip, ix, np.array([0, 0, 2]), 3)
