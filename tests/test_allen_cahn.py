"""The Allen-Cahn step alone: time-step bound and pure curvature flow."""

import numpy as np
import pytest

from phasetumour.diffuse.allen_cahn import AllenCahn, TimeStepError
from phasetumour.diffuse.phasefield import initial_phi, measures
from phasetumour.grid.refinement import Levels, grid_for_shape


def test_time_step_bound_is_refused():
    with pytest.raises(TimeStepError, match="strictly monotone only when dt < epsilon"):
        AllenCahn(epsilon=0.1, b=1.0, alpha=1.0, dt=0.1**2 / 1.0)
    with pytest.raises(TimeStepError):
        AllenCahn(epsilon=0.1, b=2.0, alpha=1.0, dt=0.008)
    AllenCahn(epsilon=0.1, b=1.0, alpha=1.0, dt=0.0099)


def _curvature_flow(eps, b=1.0, R0=1.0, t_end=0.2, dt=1e-3):
    """Relative radius errors every 50 steps of a circle under u = 0, and their times."""
    levels = Levels.from_sizes(1.2, eps / 4, 0.1, 0.3)
    sdf = lambda x, y: R0 - np.hypot(x, y)  # noqa: E731
    # Fine over the whole annulus the interface sweeps, so no regridding is needed.
    grid = grid_for_shape(levels, lambda x, y: sdf(x, y) - 0.12, 0.25)
    phi = initial_phi(sdf(grid.x, grid.y), eps)
    solver = AllenCahn(eps, b=b, alpha=1.0, dt=dt)
    u = np.zeros(grid.n_cells)
    radii, times = [], []
    for n in range(1, round(t_end / dt) + 1):
        phi = solver.step(grid, phi, u)
        if n % 50 == 0:
            radii.append(measures(phi, grid.area, eps)[2])
            times.append(n * dt)
    exact = np.sqrt(R0**2 - 2 * b * np.array(times))
    return (np.array(radii) - exact) / exact


def test_circle_under_curvature_flow_follows_exact_radius():
    """With u = 0 the circle moves by V = b kappa = -b/R, so R^2 = R0^2 - 2 b t; the
    diffuse interface follows it to O(epsilon) at h = epsilon / 4.

    Measured at t = 0.2: 3.9e-3 at epsilon = 0.1, 1.9e-3 at 0.05 (order 0.96); at 0.025
    the error (1.7e-3) is no longer set by epsilon but by the grid and time step."""
    coarse, fine = (np.abs(_curvature_flow(eps)) for eps in (0.1, 0.05))
    print("curvature flow relative radius errors", coarse, fine)
    assert fine.max() < 0.002
    assert np.log2(coarse[-1] / fine[-1]) > 0.8
