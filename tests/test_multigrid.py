"""The quadtree multigrid: Galerkin levels, the compiled V-cycle against pyamg's on the
same levels, and CG iterations that do not grow as the grid is refined."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from phasetumour.diffuse.multigrid import Multigrid, as_pyamg
from phasetumour.diffuse.phasefield import initial_phi
from phasetumour.diffuse.pressure import PressureSolver
from phasetumour.grid.refinement import Levels, grid_for_shape

EPS = 0.1


def pressure_problem(h_fine):
    levels = Levels.from_sizes(1.6, h_fine, 2 * h_fine, 0.4)
    sdf = lambda x, y: 0.9 - np.hypot(x / 1.2, y)  # noqa: E731
    grid = grid_for_shape(levels, sdf, np.pi * EPS / 2 + 4 * h_fine)
    phi = initial_phi(sdf(grid.x, grid.y), EPS)
    kappa = np.random.default_rng(2).normal(size=grid.n_cells)
    solver = PressureSolver(Q=1.2, alpha=0.7, beta=0.3, epsilon=EPS, tol=1e-10)
    solver.set_grid(grid)
    A, b = solver.assemble(phi, kappa)
    solver.multigrid.refresh(A.data)
    return grid, solver, A.copy(), b.copy()


@pytest.fixture(scope="module")
def problem():
    return pressure_problem(0.05)


def test_coarse_levels_are_galerkin_products_on_the_active_cells(problem):
    grid, solver, A, _ = problem
    mg = solver.multigrid
    h = mg.hierarchy
    assert h.n_levels >= 4 and h.sizes[-1] <= 64
    active = mg.active[:grid.n_cells].astype(bool)
    assert 0 < active.sum() < grid.n_cells  # the far outside is left out
    perm = h.permutation  # level 0 is the grid renumbered colour by colour
    assert np.array_equal(np.sort(perm), np.arange(grid.n_cells))
    swept = grid.colour[perm]  # each colour one block, the largest last
    assert np.count_nonzero(np.diff(swept)) == np.unique(swept).size - 1
    assert np.all(swept[h.last_colour[0]:] == np.bincount(grid.colour).argmax())
    fine = A[perm][:, perm]
    for lev in range(h.n_levels - 1):
        n = h.sizes[lev]
        act = mg.active[h.cell_offset[lev]:h.cell_offset[lev + 1]].astype(float)
        P = sp.csr_matrix((act, (np.arange(n), h.level_aggregate(lev))),
                          shape=(n, h.sizes[lev + 1]))
        expected = (P.T @ fine @ P).toarray()
        coarse_active = mg.active[h.cell_offset[lev + 1]:h.cell_offset[lev + 2]].astype(bool)
        expected[~coarse_active, ~coarse_active] = 1.0
        indptr, indices = h.level_pattern(lev + 1)
        data = mg.data[h.nnz_offset[lev + 1]:h.nnz_offset[lev + 2]]
        coarse = sp.csr_matrix((data, indices, indptr - indptr[0]),
                               shape=(h.sizes[lev + 1],) * 2)
        assert np.abs(coarse.toarray() - expected).max() < 1e-12 * np.abs(expected).max()
        # the coarse operator of an M-matrix stays symmetric
        assert abs(coarse - coarse.T).max() < 1e-14 * abs(coarse).max()
        fine = coarse


def test_compiled_vcycle_matches_pyamg_on_the_same_levels(problem):
    grid, solver, A, b = problem
    mg = solver.multigrid
    order = mg.hierarchy.permutation
    active = np.empty(grid.n_cells, dtype=bool)
    active[order] = mg.active[:grid.n_cells] == 1
    b = np.where(active, b, 0.0)
    reference = as_pyamg(mg)
    x_ref = np.empty_like(b)
    x_ref[order] = reference.solve(b[order], x0=np.zeros_like(b), maxiter=1, cycle="V",
                                   tol=0.0)
    x = mg.vcycle(b)
    assert np.abs(x - x_ref).max() < 1e-12 * np.abs(x_ref).max()


def test_cg_iterations_do_not_grow_with_refinement():
    """From zero to 1e-8: the count at h/4 (9 times the cells) stays within twice that
    at h (measured: 14 and 24). Piecewise-constant interpolation is not an optimal
    multigrid, so the count does grow slowly with the levels."""
    counts = []
    for h_fine in (0.05, 0.0125):
        grid, solver, A, b = pressure_problem(h_fine)
        u = np.zeros(grid.n_cells)
        iterations, residual, _ = solver.multigrid.cg(b, u, 1e-8, 0.0, 200)
        exact = sla.spsolve(A.tocsc(), b)
        assert residual <= 1e-8
        assert np.abs(u - exact).max() < 1e-6 * np.abs(exact).max()
        counts.append((grid.n_cells, iterations))
    print("cells, CG iterations:", counts)
    assert counts[1][0] > 8 * counts[0][0]
    assert counts[1][1] <= 2 * counts[0][1]
