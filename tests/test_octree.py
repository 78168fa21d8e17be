"""The tree in three dimensions (issue 13, item 1: the grid): a 2:1-balanced octree whose
leaves tile the box, whose faces tile every cell's sides, built from sorted Morton keys
with memory that goes with the leaves, not with the finest lattice; and the 2D quadtree
is the same tree with ``dim = 2`` (the rest of the suite checks it is unchanged)."""

import tracemalloc

import numpy as np
import pytest

from phasetumour.grid.morton import morton_key
from phasetumour.grid.tree import build_tree, from_leaves, uniform_tree

BOX = 1.0


def sphere_band(R, width):
    """Split the nodes within ``width`` of the sphere of radius ``R`` (and every node
    down to level 2)."""
    def rules(centre, h, level):
        r = np.sqrt(sum(c * c for c in centre))
        return (np.abs(r - R) < width + h * np.sqrt(3) / 2) | (level < 2)
    return rules


@pytest.fixture(scope="module")
def octree():
    return build_tree(BOX, 1, 6, sphere_band(0.6, 0.05), dim=3)


def test_morton_key_interleaves_three_axes():
    rng = np.random.default_rng(3)
    i, j, k = (rng.integers(0, 2**15, 200) for _ in range(3))
    expected = np.zeros(200, dtype=np.int64)
    for bit in range(15):
        for axis, v in enumerate((i, j, k)):
            expected |= ((v >> bit) & 1) << (3 * bit + axis)
    assert np.array_equal(morton_key(i, j, k), expected)


def test_leaves_tile_the_cube_in_morton_order(octree):
    assert octree.dim == 3 and np.unique(octree.level).size > 2
    assert octree.volume.sum() == pytest.approx((2 * BOX) ** 3, rel=1e-14)
    assert np.all(np.diff(octree.morton) > 0)
    assert np.array_equal(np.diff(octree.morton), (octree.span**3)[:-1])


def test_two_to_one_balance(octree):
    f = octree.faces
    jump = np.abs(octree.level[f.a] - octree.level[f.b])
    assert jump.max() == 1  # there are level jumps, none of more than one


def test_faces_tile_every_side_of_every_cell(octree):
    """On each of a cell's six sides the faces' areas add up to h^2, unless the side is
    on the boundary of the box: conservation of every flux."""
    f, n = octree.faces, octree.n_cells
    for axis in range(3):
        on = f.axis == axis
        upper = np.bincount(f.a[on], f.length[on], n)  # the cell is below the face
        lower = np.bincount(f.b[on], f.length[on], n)
        p, top = octree.position[axis], np.left_shift(1, octree.level) - 1
        side = octree.h**2
        assert np.allclose(upper[p < top], side[p < top], rtol=1e-14, atol=0)
        assert np.allclose(lower[p > 0], side[p > 0], rtol=1e-14, atol=0)
        assert np.all(upper[p == top] == 0) and np.all(lower[p == 0] == 0)


def test_hanging_faces_are_quarter_faces_at_three_quarter_distance(octree):
    f = octree.faces
    jump = octree.level[f.a] != octree.level[f.b]
    fine = np.where(octree.level[f.a] > octree.level[f.b], f.a, f.b)[jump]
    assert np.allclose(f.length[jump], octree.h[fine] ** 2)
    assert np.allclose(f.dist[jump], 1.5 * octree.h[fine])


def test_colouring_separates_neighbours(octree):
    f = octree.faces
    assert np.all(octree.colour[f.a] != octree.colour[f.b])


def test_uniform_laplacian_of_a_quadratic_is_exact():
    """The two-point flux on a uniform octree: sum_f (l/d)(u_j - u_i) = 2 |C| for
    u = x^2 + 0*y, in every cell away from the boundary."""
    tree = uniform_tree(BOX, 4, dim=3)
    st = tree.stencil
    u = tree.x**2
    rows = np.repeat(np.arange(tree.n_cells), np.diff(st.indptr))
    flux = np.bincount(rows, st.weight * (u[st.indices] - u[rows]), tree.n_cells)
    interior = ~tree.on_boundary()
    assert interior.sum() == 14**3
    assert np.allclose(flux[interior], 2 * tree.volume[interior], rtol=1e-12)


def test_from_leaves_gives_back_the_tree(octree):
    rng = np.random.default_rng(0)
    order = rng.permutation(octree.n_cells)
    again = from_leaves(BOX, octree.max_level, octree.level[order],
                        tuple(p[order] for p in octree.position))
    for a, b in ((octree.morton, again.morton), (octree.z, again.z),
                 (octree.stencil.indices, again.stencil.indices),
                 (octree.stencil.weight, again.stencil.weight)):
        assert np.array_equal(a, b)


def test_a_deep_octree_needs_memory_for_its_leaves_only():
    """Level 9: a dense lattice of the finest cells would hold 2^27 entries (1 GB of
    int64); the tree of a thin spherical band allocates a small multiple of its leaves."""
    tracemalloc.start()
    try:
        tree = build_tree(BOX, 2, 9, sphere_band(0.1, 0.0), dim=3)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert tree.level.max() == 9
    assert peak < 2000 * tree.n_cells < 2**27  # bytes: a few hundred per leaf
