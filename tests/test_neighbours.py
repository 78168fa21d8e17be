"""The mask kernels of the grid against their numpy expressions."""

import numpy as np
import pytest
import scipy.sparse as sp

from phasetumour.grid.colouring import in_order
from phasetumour.grid.neighbours import with_neighbours
from phasetumour.grid.refinement import Levels, grid_for_shape


@pytest.fixture(scope="module")
def grid():
    levels = Levels.from_sizes(2.0, 0.05, 0.1, 0.4)
    return grid_for_shape(levels, lambda x, y: 1.0 - np.hypot(x / 1.3, y), 0.2)


@pytest.mark.parametrize("layers", [1, 2, 5])
def test_with_neighbours_is_the_stencil_graphs_reach(grid, layers):
    """``layers`` products of the mask with the adjacency (a level jump included)."""
    st = grid.stencil
    adjacency = sp.csr_matrix((np.ones(st.indices.size), st.indices, st.indptr),
                              shape=(grid.n_cells,) * 2)
    rng = np.random.default_rng(layers)
    mask = rng.random(grid.n_cells) < 0.02
    expected = mask.copy()
    for _ in range(layers):
        expected = (adjacency @ expected.astype(float)) > 0
    assert np.array_equal(with_neighbours(st, mask, layers), expected)


def test_in_order_is_numpys_selection(grid):
    rng = np.random.default_rng(0)
    mask = rng.random(grid.n_cells) < 0.3
    order = grid.by_colour
    got = in_order(order, mask)
    assert got.dtype == np.int64 and np.array_equal(got, order[mask[order]])
    assert in_order(order, np.zeros(grid.n_cells, dtype=bool)).size == 0
