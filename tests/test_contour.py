"""Total curvature of the zero contour: -2 pi per component, +2 pi per hole, traced
(the reference) and counted from the topology on the band (what the history uses)."""

import numpy as np
import pytest

from phasetumour.core.errors import SimulationError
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


def test_the_step_by_step_count_follows_random_flips_of_speckle():
    """EulerCount against the full count after each of 40 rounds of random sign flips
    (many components and holes appear, merge and vanish), the numpy formula as the
    judge of both."""
    levels = Levels.from_sizes(1.0, 1 / 32, 1 / 32, 1 / 32)
    grid = grid_for_shape(levels, lambda x, y: -np.ones_like(x), 0.0)
    n = 1 << grid.max_level
    rng = np.random.default_rng(7)
    image = np.zeros((n, n), dtype=bool)
    image[2:-2, 2:-2] = rng.random((n - 4, n - 4)) < 0.4
    counter = topology.EulerCount()
    changes = 0
    previous = None
    for step in range(40):
        phi = np.where(image[grid.i, grid.j], 0.5, -0.5)
        chi = counter(grid, phi)
        expected = _gray_reference(image)
        assert chi == expected == topology.euler_characteristic(grid, phi)
        changes += previous is not None and chi != previous
        previous = chi
        flips = rng.integers(2, n - 2, size=(int(rng.integers(1, 30)), 2))
        image[flips[:, 0], flips[:, 1]] ^= True
    assert changes > 10


def test_the_step_by_step_count_follows_two_discs_merging_on_a_quadtree():
    """Two discs drawn closer on an adaptive grid: the count along the way equals the
    full count at every step, including the step where they join (2 -> 1)."""
    levels = Levels.from_sizes(2.0, 0.025, 0.05, 0.2)

    def sdf(gap):
        return lambda x, y: np.maximum(0.6 - np.hypot(x - 0.6 - gap, y),
                                       0.6 - np.hypot(x + 0.6 + gap, y))

    grid = grid_for_shape(levels, sdf(0.0), 0.4)
    counter = topology.EulerCount()
    seen = []
    for gap in np.linspace(0.1, -0.05, 31):
        phi = initial_phi(sdf(gap)(grid.x, grid.y), 0.05)
        chi = counter(grid, phi)
        assert chi == topology.euler_characteristic(grid, phi)
        seen.append(chi)
    assert seen[0] == 2 and seen[-1] == 1


def test_the_step_by_step_count_gives_up_where_the_full_count_does():
    """A sign change next to a coarser leaf: the update falls back to the full count,
    which refuses with the message of the band leaving the finest cells."""
    levels = Levels.from_sizes(2.0, 0.025, 0.1, 0.4)
    sdf = lambda x, y: 1.0 - np.hypot(x, y)  # noqa: E731
    grid = grid_for_shape(levels, sdf, 0.2)
    phi = initial_phi(sdf(grid.x, grid.y), 0.05)
    counter = topology.EulerCount()
    assert counter(grid, phi) == 1
    coarse = np.flatnonzero((grid.level < grid.max_level) & (phi < 0))[0]
    phi = phi.copy()
    phi[coarse] = 0.5
    with pytest.raises(SimulationError, match="left the finest cells"):
        counter(grid, phi)
    with pytest.raises(SimulationError, match="left the finest cells"):
        topology.euler_characteristic(grid, phi)
    # the counter is still that of the last count it made, and goes on from there
    phi[coarse] = -1.0
    assert counter(grid, phi) == 1
    assert counter(grid, -np.ones(grid.n_cells)) == 0  # the tissue gone
    assert counter(grid, initial_phi(sdf(grid.x, grid.y), 0.05)) == 1
