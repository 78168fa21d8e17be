"""The mask kernels of the grid against their numpy expressions."""

import numpy as np
import pytest
import scipy.sparse as sp

from phasetumour.grid.colouring import in_colour_runs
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


@pytest.mark.parametrize("fraction", [0.0, 0.01, 0.3, 1.0])
def test_in_colour_runs_is_numpys_selection_and_its_colour_changes(grid, fraction):
    rng = np.random.default_rng(0)
    mask = rng.random(grid.n_cells) < fraction
    order = grid.by_colour
    cells, starts = in_colour_runs(order, mask, grid.colour)
    expected = order[mask[order]]
    assert cells.dtype == np.int64 and np.array_equal(cells, expected)
    changes = np.flatnonzero(np.diff(grid.colour[expected])) + 1
    first = [0] if expected.size else []
    assert np.array_equal(starts, np.concatenate([first, changes, [expected.size]]))
    assert len(np.unique(grid.colour)) > 1


@pytest.mark.parametrize("dim", [2, 3])
def test_face_table_is_every_same_level_leaf_one_step_along_an_axis(dim):
    """Against the definition, by a dictionary of (level, position): a leaf of the same
    level one lattice step away along one axis, else -1 (a coarser or finer leaf there,
    or the box's edge; a level jump is in the grid)."""
    levels = Levels.from_sizes(1.2, 0.05 if dim == 2 else 0.1, 0.2, 0.4, dim=dim)
    if dim == 2:
        grid = grid_for_shape(levels, lambda x, y: 0.7 - np.hypot(x, y), 0.2)
    else:
        grid = grid_for_shape(levels, lambda x, y, z: 0.7 - np.sqrt(x * x + y * y + z * z),
                              0.2)
    table = grid.face_neighbours
    assert table.shape == (grid.n_cells, 2 * dim) and not table.flags.writeable
    where = {(int(lev), *map(int, p)): c
             for c, (lev, *p) in enumerate(zip(grid.level, *grid.position))}
    expected = np.full_like(table, -1)
    for c in range(grid.n_cells):
        p = [int(q[c]) for q in grid.position]
        for axis in range(dim):
            for side, step in enumerate((-1, 1)):
                q = list(p)
                q[axis] += step
                expected[c, 2 * axis + side] = where.get((int(grid.level[c]), *q), -1)
    assert np.array_equal(table, expected)
    assert np.count_nonzero(np.diff(grid.level) != 0) > 0  # the level jumps are there
    assert (table >= 0).mean() > 0.8
