"""Total curvature of the zero contour: -2 pi per component, +2 pi per hole."""

import numpy as np
import pytest

from phasetumour.contour import total_curvature, zero_contours
from phasetumour.grid.refinement import Levels, grid_for_shape
from phasetumour.phasefield import initial_phi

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
    lines = zero_contours(grid, phi)
    contour_length = sum(np.hypot(*np.diff(line, axis=0).T).sum() for line in lines)
    assert contour_length == pytest.approx(length, rel=2e-3)
