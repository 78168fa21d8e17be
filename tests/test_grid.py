"""The quadtree: balance, face geometry, conservative transfer, a converging Poisson solve."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from phasetumour.diffuse.operators import stiffness
from phasetumour.diffuse.phasefield import initial_phi
from phasetumour.grid import uniform_grid
from phasetumour.grid.refinement import Levels, fine_margin, grid_for_phase, grid_for_shape
from phasetumour.grid.transfer import Transfer

EPS = 0.075


def circle(R, cx=0.0):
    return lambda x, y: R - np.hypot(x - cx, y)


@pytest.fixture(scope="module")
def levels():
    return Levels.from_sizes(3.0, 0.025, 0.05, 0.4)


@pytest.fixture(scope="module")
def grids(levels):
    """An initial grid and the grid after the interface moved and the grid followed."""
    first = grid_for_shape(levels, circle(1.5), np.pi * EPS / 2 + 0.1)
    moved = initial_phi(circle(1.3, 0.4)(first.x, first.y), EPS)
    second = grid_for_phase(levels, first, moved, 0.1)
    return first, second


def level_jump(grid):
    f = grid.faces
    return np.abs(grid.level[f.a] - grid.level[f.b])


def test_levels_follow_target_sizes(levels):
    assert (levels.coarse, levels.interior, levels.fine) == (4, 7, 8)
    assert levels.h_fine == pytest.approx(6.0 / 256)


def test_two_to_one_balance_after_regridding(grids):
    for grid in grids:
        assert level_jump(grid).max() == 1  # there are jumps, none of more than one level
    assert grids[0].n_cells != grids[1].n_cells


def test_leaves_tile_the_box_in_morton_order(grids):
    for grid in grids:
        assert grid.area.sum() == pytest.approx(36.0, rel=1e-14)
        assert np.all(np.diff(grid.morton) > 0)
        assert np.array_equal(np.diff(grid.morton), (grid.span**2)[:-1])


def test_face_normals_times_lengths_sum_to_zero(grids):
    for grid in grids:
        f, n = grid.faces, grid.n_cells
        inner = ~grid.on_boundary()
        for axis in (0, 1):
            w = f.length * (f.axis == axis)
            closure = np.bincount(f.a, w, n) - np.bincount(f.b, w, n)
            assert np.abs(closure[inner]).max() == 0.0
        perimeter = np.bincount(f.a, f.length, n) + np.bincount(f.b, f.length, n)
        assert np.allclose(perimeter[inner], 4 * grid.h[inner], rtol=0, atol=1e-14)


def test_fine_band_covers_the_interface(levels, grids):
    first, second = grids
    phi = initial_phi(circle(1.3, 0.4)(first.x, first.y), EPS)
    moved = Transfer(first, second)(phi)
    band = np.abs(moved) < 1
    assert np.all(second.level[band] == levels.fine)
    assert fine_margin(second, levels)[band].min() >= 0.1 - levels.h_fine


@pytest.mark.parametrize("reach", [0.02, 0.05, 0.1])
def test_bounded_fine_margin_is_the_nearest_coarse_centre_by_brute_force(levels, grids,
                                                                       reach):
    """Below ``reach`` the bounded margin (measured only a few faces from a coarser
    leaf) is the unbounded definition: every fine leaf's distance to the nearest centre
    of a coarser leaf, less that leaf's half-size, found here over all pairs."""
    grid = grids[1]
    fine = grid.level == levels.fine
    centres = np.column_stack(grid.centre)
    d = np.linalg.norm(centres[fine][:, None, :] - centres[~fine][None, :, :], axis=2)
    nearest = np.argmin(d, axis=1)
    expected = d[np.arange(d.shape[0]), nearest] - grid.h[~fine][nearest] / 2
    margin = fine_margin(grid, levels, reach)
    assert np.all(margin[~fine] == 0.0)
    near = expected < reach
    assert near.any() and not near.all()
    assert np.array_equal(margin[fine] < reach, near)
    assert np.allclose(margin[fine][near], expected[near], rtol=0, atol=1e-14)


def test_transfer_is_conservative_and_copies_on_refinement(grids):
    first, second = grids
    rng = np.random.default_rng(0)
    values = rng.normal(size=first.n_cells)
    moved = Transfer(first, second)(values)
    assert np.dot(moved, second.area) == pytest.approx(np.dot(values, first.area), rel=1e-13)
    back = Transfer(second, first)(moved)
    assert np.dot(back, first.area) == pytest.approx(np.dot(values, first.area), rel=1e-13)
    same = np.isin(second.morton, first.morton) & np.isin(
        second.level, first.level)
    # Leaves that are finer on the new grid copy the old value exactly.
    finer = Transfer(first, second)
    parent = finer.src[np.searchsorted(np.union1d(first.morton, second.morton), second.morton)]
    refined = second.level > first.level[parent]
    assert np.array_equal(moved[refined], values[parent[refined]])
    assert same.any()


def test_uniform_grid_is_one_level():
    grid = uniform_grid(1.0, 4)
    assert grid.n_cells == 256 and np.all(grid.level == 4)
    assert grid.faces.a.size == 2 * 16 * 15


def poisson_error(base, fine):
    """-Laplace(u) + u = f with zero flux on [-1, 1]^2, u = cos(pi x) cos(pi y), on a grid
    refined around a circle (so the solution crosses level jumps)."""
    levels = Levels(box=1.0, coarse=base, interior=base + 1, fine=fine)
    grid = grid_for_shape(levels, circle(0.5), 0.05)
    exact = np.cos(np.pi * grid.x) * np.cos(np.pi * grid.y)
    A = stiffness(grid) + sp.diags(grid.area)
    u = spla.spsolve(A.tocsc(), grid.area * (2 * np.pi**2 + 1) * exact)
    return np.abs(u - exact).max(), level_jump(grid).max(), grid.h.max()


def test_manufactured_poisson_converges_across_level_jumps():
    results = [poisson_error(b, b + 2) for b in (3, 4, 5, 6)]
    errors = np.array([r[0] for r in results])
    h = np.array([r[2] for r in results])
    assert all(r[1] == 1 for r in results)
    rate = np.polyfit(np.log(h), np.log(errors), 1)[0]
    assert rate > 0.9, (errors, rate)


def test_greedy_colouring_separates_face_neighbours():
    from phasetumour.grid.colouring import sweep_order
    from phasetumour.grid.refinement import Levels, grid_for_shape

    levels = Levels.from_sizes(2.0, 0.05, 0.2, 0.5)
    grid = grid_for_shape(levels, lambda x, y: 1.0 - np.hypot(x, y), 0.2)
    st = grid.stencil
    rows = np.repeat(np.arange(grid.n_cells), np.diff(st.indptr))
    off = rows != st.indices
    assert np.all(grid.colour[rows[off]] != grid.colour[st.indices[off]])
    assert grid.colour.max() <= 3
    order, starts = sweep_order(grid.colour)
    last = starts[-2]
    assert np.array_equal(np.sort(order), np.arange(grid.n_cells))
    swept = grid.colour[order]
    assert np.count_nonzero(np.diff(swept)) == np.unique(swept).size - 1  # classes contiguous
    # each class is one run between two starts
    assert starts[0] == 0 and starts[-1] == grid.n_cells
    for a, b in zip(starts[:-1], starts[1:]):
        assert b > a and np.all(swept[a:b] == swept[a])
    # the last class is the largest
    assert np.all(swept[last:] == swept[-1]) and swept[last - 1] != swept[-1]
    assert grid.n_cells - last == np.bincount(grid.colour).max()


def test_greedy_colouring_of_a_uniform_grid_is_the_checkerboard():
    grid = uniform_grid(1.0, 4)
    assert np.array_equal(grid.colour, (grid.i + grid.j) % 2)


def test_colour_orders_are_the_stable_sorts_of_the_int64_keys(grids):
    # the uint8 radix sort must give the order of the int64 merge sort, to the index
    from phasetumour.grid.colouring import small_keys, sweep_order

    for grid in grids:
        assert np.array_equal(grid.by_colour, np.argsort(grid.colour, kind="stable"))
        order, _ = sweep_order(grid.colour)
        counts = np.bincount(grid.colour)
        rank = np.empty(counts.size, dtype=np.int64)
        rank[np.argsort(counts, kind="stable")] = np.arange(counts.size)
        assert np.array_equal(order, np.argsort(rank[grid.colour], kind="stable"))
    wide = np.random.default_rng(1).integers(0, 300, 1000)
    assert small_keys(wide) is wide  # past 255 the keys stay as they are
    assert np.array_equal(np.argsort(small_keys(wide % 7), kind="stable"),
                          np.argsort(wide % 7, kind="stable"))


def reference_phase_rules(levels, grid, phi, buffer):
    """The rules by a KD-tree query of every node (what phase_rules spares)."""
    from scipy.spatial import cKDTree

    from phasetumour.grid.refinement import _half_diagonal
    band, inner = np.abs(phi) < 1.0, phi >= 1.0
    h_band = grid.h[band].max()
    band_tree = cKDTree(np.column_stack([c[band] for c in grid.centre]))
    inner_tree = cKDTree(np.column_stack([c[inner] for c in grid.centre]))

    def rules(centre, h, level):
        pts = np.column_stack(centre)
        reach = buffer + _half_diagonal(h, levels.dim) + _half_diagonal(h_band, levels.dim)
        split = band_tree.query(pts, distance_upper_bound=reach)[0] < reach
        if level < levels.interior:
            split |= inner_tree.query(pts, p=np.inf, distance_upper_bound=h / 2)[0] < h / 2
        return split
    return rules


@pytest.mark.parametrize("dim, speckle", [(2, False), (3, False), (2, True), (3, True)])
def test_phase_rules_decide_every_node_as_a_query_of_each_would(dim, speckle):
    from phasetumour.grid.refinement import phase_rules
    from phasetumour.grid.tree import build_tree

    levels = Levels.from_sizes(2.0, 0.02 if dim == 2 else 0.06, 0.1, 0.5, dim=dim)
    first = grid_for_shape(levels, lambda *c: 1.0 - np.sqrt(sum(x * x for x in c)), 0.15)
    # a shifted ellipse, so that the band moves off the old fine cells
    r = np.sqrt(((first.x - 0.2) / 1.2) ** 2 + sum(c ** 2 for c in first.centre[1:]))
    phi = initial_phi(0.8 - r, EPS)
    if speckle:  # interior cells of every level, the coarse ones' centres on node sides
        phi[np.random.default_rng(5).random(first.n_cells) < 0.05] = 1.0
        assert np.unique(first.level[phi >= 1.0]).size >= 3
    logs = []
    for make in (phase_rules, reference_phase_rules):
        rules, log = make(levels, first, phi, 0.04), {}

        def recorded(centre, h, level, rules=rules, log=log):
            split = rules(centre, h, level)
            log[level] = (np.column_stack(centre).copy(), split.copy())
            return split
        tree = build_tree(levels.box, levels.coarse, levels.fine, recorded, dim)
        logs.append((tree, log))
    (tree, log), (ref_tree, ref_log) = logs
    assert np.array_equal(tree.level, ref_tree.level)
    assert np.array_equal(tree.morton, ref_tree.morton)
    assert log.keys() == ref_log.keys() and len(log) >= 3
    for level in log:
        assert np.array_equal(log[level][0], ref_log[level][0])
        assert np.array_equal(log[level][1], ref_log[level][1])


def test_transfer_overlaps_are_those_of_a_sorted_union_and_two_searches(grids):
    from phasetumour.grid.morton import sorted_union

    first, second = grids
    for old, new in ((first, second), (second, first), (first, first)):
        move = Transfer(old, new)
        cuts = sorted_union(old.morton, new.morton)
        length = np.diff(np.append(cuts, 1 << (2 * old.max_level))).astype(float)
        src = np.searchsorted(old.morton, cuts, side="right") - 1
        dst = np.searchsorted(new.morton, cuts, side="right") - 1
        norm = np.bincount(dst, weights=length, minlength=new.n_cells)
        for ours, theirs in ((move.length, length), (move.src, src), (move.dst, dst),
                             (move.norm, norm)):
            assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
