"""Total curvature of the zero contour: -2 pi per component, +2 pi per hole, traced
(the reference) and counted from the topology on the band (what the history uses)."""

import numpy as np
import pytest

from phasetumour.diffuse import topology
from phasetumour.diffuse.contour import total_curvature, zero_contours
from phasetumour.diffuse.phasefield import initial_phi
from phasetumour.grid.refinement import Levels, grid_for_shape

SHAPES = {
    "circle": (lambda x, y: 1.5 - np.hypot(x, y), -2.0, 2 * np.pi * 1.5),
    "annulus": (lambda x, y: np.minimum(2.0 - np.hypot(x, y), np.hypot(x, y) - 0.8), 0.0,
                2 * np.pi * 2.8),
    "two discs": (lambda x, y: np.maximum(1 - np.hypot(x - 1.3, y), 1 - np.hypot(x + 1.3, y)),
                  -4.0, 4 * np.pi),
}


@pytest.mark.parametrize("name", SHAPES)
def test_total_curvature_counts_components_and_holes(name):
    sdf, turns, length = SHAPES[name]
    levels = Levels.from_sizes(3.0, 0.025, 0.05, 0.4)
    grid = grid_for_shape(levels, sdf, 0.3)
    phi = initial_phi(sdf(grid.x, grid.y), 0.075)
    assert total_curvature(grid, phi) == pytest.approx(turns * np.pi, abs=1e-9)
    assert topology.total_curvature(grid, phi) == pytest.approx(turns * np.pi, abs=1e-12)
    lines = zero_contours(grid, phi)
    contour_length = sum(np.hypot(*np.diff(line, axis=0).T).sum() for line in lines)
    assert contour_length == pytest.approx(length, rel=2e-3)


def test_a_diagonal_contact_neither_joins_nor_closes_a_hole():
    """Two squares of the finest lattice touching at a corner: two components (the
    4-connectivity of test_merging), and the complement has no hole."""
    levels = Levels.from_sizes(1.0, 0.125, 0.125, 0.125)
    grid = grid_for_shape(levels, lambda x, y: -np.ones_like(x), 0.0)
    phi = -np.ones(grid.n_cells)
    for ci, cj in ((7, 7), (8, 8)):
        phi[(grid.i == ci) & (grid.j == cj)] = 1.0
    assert topology.euler_characteristic(grid, phi) == 2
    phi[(grid.i == 7) & (grid.j == 8)] = 1.0  # now an L of three: one component
    assert topology.euler_characteristic(grid, phi) == 1


def _gray_reference(tissue):
    """Gray's chi of a pixel image (True = tissue, 4-connected) by numpy."""
    a, b = tissue[:-1, :-1], tissue[1:, :-1]
    d, f = tissue[:-1, 1:], tissue[1:, 1:]
    count = a.astype(int) + b + d + f
    n1, n3 = np.sum(count == 1), np.sum(count == 3)
    n_diagonal = np.sum((count == 2) & (a == f))
    return (n1 - n3 + 2 * n_diagonal) / 4


@pytest.mark.parametrize("seed", range(6))
def test_euler_characteristic_matches_a_numpy_count_on_random_pixels(seed):
    """Random speckle (many components, holes and diagonal contacts) on a uniform
    lattice, kept off the box's edge: the band kernel against Gray's formula over every
    block of the image."""
    levels = Levels.from_sizes(1.0, 1 / 32, 1 / 32, 1 / 32)
    grid = grid_for_shape(levels, lambda x, y: -np.ones_like(x), 0.0)
    n = 1 << grid.max_level
    assert grid.n_cells == n * n
    rng = np.random.default_rng(seed)
    image = np.zeros((n, n), dtype=bool)
    image[2:-2, 2:-2] = rng.random((n - 4, n - 4)) < 0.3 + 0.1 * seed
    phi = np.where(image[grid.i, grid.j], rng.uniform(0.01, 1.0, grid.n_cells),
                   -rng.uniform(0.0, 1.0, grid.n_cells))
    expected = _gray_reference(image)
    assert expected == int(expected)
    assert topology.euler_characteristic(grid, phi) == expected
