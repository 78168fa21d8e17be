"""The Allen-Cahn step alone: time-step bound and pure curvature flow."""

import numba
import numpy as np
import pytest

from phasetumour.core.parallel import PARALLEL_MIN, threads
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


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one core: nothing to share")
def test_the_step_is_the_same_to_the_bit_on_one_thread_and_two():
    """The projected SOR sweeps a colour of PARALLEL_MIN cells or more on all threads;
    no two cells of a colour are neighbours, so the sweeps, the complementarity check
    and the curvature extension may not depend on the thread count."""
    eps = 0.05
    levels = Levels.from_sizes(1.2, eps / 10, 0.1, 0.3)
    sdf = lambda x, y: 1.0 - np.hypot(x, y)  # noqa: E731
    grid = grid_for_shape(levels, sdf, np.pi * eps / 2 + 4 * eps / 10)
    phi = initial_phi(sdf(grid.x, grid.y), eps)
    u = 2.0 * np.sin(3 * grid.x) - 1.0
    assert np.bincount(grid.colour[np.abs(phi) < 1]).max() >= PARALLEL_MIN
    results = []
    for count in (1, 2):
        with threads(count):
            solver = AllenCahn(eps, b=0.5, alpha=0.5, dt=2e-3, coupling="consistent")
            new = solver.step(grid, phi, u)
            kappa = solver.curvature(new, phi, u, np.zeros(grid.n_cells),
                                     forcing=solver.last_forcing)
            results.append((new, kappa, solver.last_sweeps, solver.last_residual))
    (new1, kappa1, *rest1), (new2, kappa2, *rest2) = results
    assert np.array_equal(new1, new2) and np.array_equal(kappa1, kappa2)
    assert rest1 == rest2 and rest1[1] < solver.tol and rest1[0] > 5
