"""The quadtree multigrid: Galerkin levels, the compiled V-cycle against pyamg's on the
same levels, and CG iterations that do not grow as the grid is refined."""

import numba
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from phasetumour.core.parallel import BLOCK, PARALLEL_MIN, dot, threads
from phasetumour.diffuse.multigrid import FLUX_SCALE, OMEGA, Multigrid, as_pyamg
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


@pytest.mark.parametrize("h_fine, n_threads", [(0.05, 1), (0.02, 1), (0.02, 2)])
def test_the_solve_assembles_level_0_in_place_as_the_grid_order_matrix_gathered(
        h_fine, n_threads):
    """The solve writes the matrix straight into the multigrid's finest level, with its
    activity flags and reciprocal diagonal: to the bit what the grid-order assembly
    gives once gathered by refresh(), and solver.matrix gives that matrix back (at
    h = 0.02 the grid has more than PARALLEL_MIN cells, so the rows are filled on all
    threads through the maps)."""
    grid, solver, A, b = pressure_problem(h_fine)
    mg, h = solver.multigrid, solver.multigrid.hierarchy
    n, nnz = grid.n_cells, h.nnz_offset[1]
    assert (n >= PARALLEL_MIN) == (h_fine < 0.05)
    gathered = mg.data[:nnz].copy(), mg.active[:n].copy(), mg.inverse[:n].copy()
    fresh = PressureSolver(Q=1.2, alpha=0.7, beta=0.3, epsilon=EPS, tol=1e-10)
    fresh.set_grid(grid)
    phi = initial_phi(0.9 - np.hypot(grid.x / 1.2, grid.y), EPS)
    kappa = np.random.default_rng(2).normal(size=n)
    with threads(min(n_threads, numba.config.NUMBA_NUM_THREADS)):
        fresh._assemble_level0(phi, kappa)
    for name, expected, got in zip(("values", "active", "inverse"), gathered,
                                   fresh.multigrid.level0()):
        assert np.array_equal(got.view(np.uint8), expected.view(np.uint8)), name
    assert np.array_equal(fresh._rhs0.view(np.uint8), b[h.permutation].view(np.uint8))
    assert (fresh.matrix != A).nnz == 0
    assert 0 < gathered[1].sum() < n


def scaled_galerkin(fine, P, coarse_active, scale):
    """The numpy reference of kernels.galerkin: P^T A P with its flux part (everything
    but the row sums, which are the reaction) scaled, identity rows where inactive."""
    coarse = (P.T @ fine @ P).toarray()
    reaction = coarse.sum(axis=1)
    coarse *= scale
    coarse[np.diag_indices_from(coarse)] += reaction - coarse.sum(axis=1)
    coarse[~coarse_active, ~coarse_active] = 1.0
    return coarse


@pytest.mark.parametrize("scale", [None, 1.0])
def test_coarse_levels_are_scaled_galerkin_products_on_the_active_cells(problem, scale):
    """Each coarse level is P^T A P of the level above with the flux scaled by
    flux_scale (the default, and 1: the Galerkin products themselves)."""
    grid, solver, A, _ = problem
    mg = solver.multigrid
    if scale is not None:
        mg = Multigrid(grid, flux_scale=scale)
        mg.refresh(A.data)
    scale = mg.flux_scale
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
        coarse_active = mg.active[h.cell_offset[lev + 1]:h.cell_offset[lev + 2]].astype(bool)
        expected = scaled_galerkin(fine, P, coarse_active, scale)
        indptr, indices = h.level_pattern(lev + 1)
        data = mg.data[h.nnz_offset[lev + 1]:h.nnz_offset[lev + 2]]
        coarse = sp.csr_matrix((data, indices, indptr - indptr[0]),
                               shape=(h.sizes[lev + 1],) * 2)
        assert np.abs(coarse.toarray() - expected).max() < 1e-12 * np.abs(expected).max()
        # the coarse operator of an M-matrix stays symmetric, and an M-matrix
        assert abs(coarse - coarse.T).max() < 1e-14 * abs(coarse).max()
        off = coarse - sp.diags(coarse.diagonal())
        assert off.max() <= 0.0
        assert np.all(coarse.diagonal() >= -off.sum(axis=1).A1 * (1 - 1e-12))
        fine = sp.csr_matrix(expected)


def test_scaling_the_coarse_flux_cuts_cg_iterations():
    """From zero to 1e-8 on the test problem: the flux scaled by FLUX_SCALE (no
    over-correction) against the Galerkin products with the earlier over-correction of
    1.2 and with none (measured: 11 against 14 and 17)."""
    grid, solver, A, b = pressure_problem(0.05)
    counts = {}
    for scale, omega in ((FLUX_SCALE, OMEGA), (1.0, 1.2), (1.0, 1.0)):
        mg = Multigrid(grid, omega=omega, flux_scale=scale)
        mg.refresh(A.data)
        u = np.zeros(grid.n_cells)
        counts[scale, omega], residual, _ = mg.cg(b, u, 1e-8, 0.0, 200)
        assert residual <= 1e-8
    print("CG iterations (flux scale, omega):", counts)
    assert OMEGA == 1.0 and 0.5 <= FLUX_SCALE < 1.0
    assert counts[FLUX_SCALE, OMEGA] < min(counts[1.0, 1.2], counts[1.0, 1.0])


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
    at h (measured: 11 and 14; 14 and 24 with the Galerkin products over-corrected by
    1.2). Piecewise-constant interpolation is not an optimal multigrid, so the count
    does grow slowly with the levels."""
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


def test_a_lagged_coarse_refresh_keeps_an_spd_cycle_and_cg_converges():
    """Coarse operators of an earlier matrix (refresh(..., coarse=False), as the pressure
    solver does between rebuilds): level 0 follows the new matrix, the coarse levels stay,
    and the V-cycle is still a symmetric positive definite preconditioner, so CG reaches
    the new system's solution. The new phi is shifted so that the active cells change."""
    grid, solver, A1, b1 = pressure_problem(0.05)
    mg = solver.multigrid
    h = mg.hierarchy
    coarse_before = mg.data[h.nnz_offset[1]:].copy()
    sdf = lambda x, y: 0.9 - np.hypot(x / 1.2 - 0.03, y + 0.02)  # noqa: E731
    phi2 = initial_phi(sdf(grid.x, grid.y), EPS)
    A2, b2 = solver.assemble(phi2, np.zeros(grid.n_cells))
    A2, b2 = A2.copy(), b2.copy()
    active_before = mg.active[:grid.n_cells].copy()
    mg.refresh(A2.data, coarse=False)
    assert np.array_equal(mg.data[h.nnz_offset[1]:], coarse_before)
    assert not np.array_equal(mg.active[:grid.n_cells], active_before)
    rng = np.random.default_rng(3)
    live = np.empty(grid.n_cells, dtype=bool)
    live[h.permutation] = mg.active[:grid.n_cells] == 1
    x, y = (np.where(live, rng.normal(size=grid.n_cells), 0.0) for _ in range(2))
    Mx, My = mg.vcycle(x), mg.vcycle(y)
    assert abs(x @ My - y @ Mx) < 1e-10 * abs(x @ Mx)
    assert x @ Mx > 0 and y @ My > 0
    u = np.zeros(grid.n_cells)
    iterations, residual, _ = mg.cg(b2, u, 1e-10, 0.0, 200)
    exact = sla.spsolve(A2.tocsc(), b2)
    assert residual <= 1e-10 and np.abs(u - exact).max() < 1e-7 * np.abs(exact).max()
    u_full = np.zeros(grid.n_cells)
    mg.refresh(A2.data)
    full, _, _ = mg.cg(b2, u_full, 1e-10, 0.0, 200)
    print(f"CG iterations: lagged coarse levels {iterations}, refreshed {full}")
    # the lag costs iterations (measured 22 against 13 for this shift of over half a
    # cell, far more than a time step moves the front): a regression guard
    assert iterations <= 2 * full


@pytest.mark.parametrize("shift", [0.005, 0.01, 0.03])
def test_a_short_warm_solve_corrects_the_tissues_offset(shift):
    """Warm-started from the solution for one phi, a solve for phi moved by ``shift``
    (a tenth to six tenths of a cell) stopped at a residual cut of 0.3, as the pressure
    solver's are. The start's error is nearly one constant over the tissue; CG's few
    iterations leave part of it, and the Galerkin correction along the tissue's
    indicator removes it. Against a direct solve, the error's mean over the band as a
    fraction of the start's, corrected and not, measured: 0.0035 and 0.051, 0.0006 and
    0.041 for the moves below half a cell; 0.0055 and 0.0026 for 0.6 of a cell (the
    mode is then no longer the error's bulk). The energy norm of the error is never
    larger: the correction is a Galerkin projection."""
    grid, solver, A1, b1 = pressure_problem(0.05)
    mg = solver.multigrid
    start = sla.spsolve(A1.tocsc(), b1)
    sdf = lambda x, y: 0.9 - np.hypot(x / 1.2 - shift, y)  # noqa: E731
    phi2 = initial_phi(sdf(grid.x, grid.y), EPS)
    A2, b2 = solver.assemble(phi2, np.zeros(grid.n_cells))
    A2, b2 = A2.copy(), b2.copy()
    mg.refresh(A2.data)
    exact = sla.spsolve(A2.tocsc(), b2)
    band = np.abs(phi2) < 1
    results = {}
    for tissue in (phi2 > -1, None):
        u = start.copy()
        iterations, residual, initial = mg.cg(b2, u, 1e-12, 0.3, 200, tissue=tissue)
        assert 0 < iterations <= 3 and residual <= 0.3 * initial
        e = u - exact
        results[tissue is None] = (np.mean(e[band]) / np.mean((start - exact)[band]),
                                   e @ A2 @ e, iterations)
    print(f"band mean error over the start's, energy, iterations (corrected, not): {results}")
    (mean, energy, its), (mean_raw, energy_raw, its_raw) = results[False], results[True]
    assert its == its_raw and energy <= energy_raw and abs(mean) < 0.01
    if shift < 0.5 * grid.h.min():
        assert abs(mean) < 0.1 * abs(mean_raw)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one core: nothing to share")
def test_the_cycle_and_cg_are_the_same_to_the_bit_on_one_thread_and_two():
    """Above PARALLEL_MIN cells the sweeps run colour by colour on all threads, the
    Galerkin sums coarse row by coarse row and the inner products (and the tissue
    offset's sums) by fixed blocks: none of it may depend on the number of threads."""
    grid, solver, A, b = pressure_problem(0.02)
    mg = solver.multigrid
    h = mg.hierarchy
    assert np.diff(h.colour_start[h.colour_ptr[0]:h.colour_ptr[1]]).max() >= PARALLEL_MIN
    assert h.sizes[1] >= PARALLEL_MIN and grid.n_cells >= 4 * BLOCK
    tissue = np.random.default_rng(4).random(grid.n_cells) < 0.6
    results = []
    for count in (1, 2):
        with threads(count):
            mg.refresh(A.data)
            levels = mg.data.copy(), mg.active.copy(), mg.inverse.copy()
            cycle = mg.vcycle(b)
            u = np.zeros(grid.n_cells)
            iterations, residual, _ = mg.cg(b, u, 1e-10, 0.0, 200)
            # and a short solve with the tissue's offset, whose sums run on all threads
            v = np.zeros(grid.n_cells)
            short = mg.cg(b, v, 1e-10, 0.01, 200, tissue=tissue)
            results.append((levels, (cycle, u, v), (iterations, residual, short,
                                                    dot(b, u, b.size))))
    (levels1, vectors1, numbers1), (levels2, vectors2, numbers2) = results
    for one, two in zip(levels1 + vectors1, levels2 + vectors2):
        assert np.array_equal(one, two)
    assert numbers1 == numbers2 and numbers1[1] <= 1e-10
    short_iterations, short_residual, _ = numbers1[2]
    assert 0 < short_iterations < numbers1[0] and short_residual > 1e-10
    # and the blocks add up to the sum: dot against numpy's to rounding
    assert abs(dot(b, u, b.size) - b @ u) <= 1e-12 * abs(b) @ abs(u)
