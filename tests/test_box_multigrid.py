"""The box multigrid of the cut-cell solve (``parametric.multigrid``): Galerkin levels,
the compiled V-cycle against pyamg's on the same levels, CG iterations that do not grow
as the grid is refined, and the compiled vertex fit against its numpy reference."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from parametric import bulk
from parametric.multigrid import levels
from parametric.curve import vertex_normals
from parametric.cutcell import cut_cells
from parametric.multigrid import BoxMultigrid, as_pyamg, coarse_size, interpolation
from parametric.reconstruct import reconstruct, reconstruct_reference

ALPHA = 0.3


def star(n, centre=(0.1, 0.05)):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = 1.0 + 0.2 * np.cos(3.0 * t)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def robin(v):
    return 1.0 + 0.5 * np.sin(3.0 * np.arctan2(v[:, 1], v[:, 0]))


def problem(h, n=600):
    v = star(n)
    geom = cut_cells(v, h)
    multigrid, rhs, box = bulk._box_system(geom, ALPHA, robin(v), 1.0)
    multigrid.refresh()
    A, b = bulk.assemble(geom, ALPHA, robin(v), 1.0)
    return v, geom, multigrid, rhs, box, A, b


@pytest.fixture(scope="module")
def coarse_problem():
    return problem(0.05)


def test_interpolation_is_linear_and_keeps_a_ring():
    for n in (5, 8, 30, 31, 32):
        index, weight = interpolation(n)
        assert np.allclose(weight.sum(axis=1), 1.0)
        assert index.min() >= 0 and index.max() < coarse_size(n)
        # a linear function on the coarse centres (fine coordinate 3 (I - 1) + 1) is
        # reproduced at the fine centres
        coarse = 3.0 * (np.arange(coarse_size(n)) - 1) + 1.0
        assert np.allclose((weight * coarse[index]).sum(axis=1), np.arange(n))
        # fine cells 1 .. n - 2 use coarse cells 1 .. coarse_size - 2 only
        used = index[1:-1][weight[1:-1] > 0]
        assert used.min() >= 1 and used.max() <= coarse_size(n) - 2


def test_fine_level_is_the_assembled_matrix(coarse_problem):
    _, geom, multigrid, rhs, box, A, b = coarse_problem
    fine = multigrid.matrix(0)
    assert abs(fine[box][:, box] - A).max() == 0.0
    assert np.array_equal(rhs[box], b)
    outside = np.setdiff1d(np.arange(rhs.size), box)
    assert np.all(rhs[outside] == 0.0)
    assert abs(fine[outside][:, outside] - sp.identity(outside.size)).max() == 0.0


def test_coarse_levels_are_galerkin_products_on_the_active_cells(coarse_problem):
    multigrid = coarse_problem[2]
    assert multigrid.n_levels >= 3
    assert multigrid.nx[-1] * multigrid.ny[-1] <= 64
    for lev in range(multigrid.n_levels - 1):
        P = multigrid.prolongation(lev)
        fine = multigrid.matrix(lev)
        active = multigrid.active[multigrid.cell_offset[lev]:
                                  multigrid.cell_offset[lev + 1]].astype(bool)
        fine = sp.diags(active.astype(float)) @ fine
        expected = (P.T @ fine @ P).toarray()
        coarse_active = multigrid.active[multigrid.cell_offset[lev + 1]:
                                         multigrid.cell_offset[lev + 2]].astype(bool)
        assert np.array_equal(coarse_active, np.abs(P).sum(axis=0).A1 > 0)
        expected[~coarse_active, ~coarse_active] = 1.0
        coarse = multigrid.matrix(lev + 1)
        scale = np.abs(expected).max()
        assert np.abs(coarse.toarray() - expected).max() < 1e-13 * scale
        assert abs(coarse - coarse.T).max() < 1e-14 * scale
        # the ring along the box's edges stays inactive
        nx, ny = multigrid.shapes[lev + 1]
        ring = coarse_active.reshape(nx, ny)
        assert not (ring[0].any() or ring[-1].any() or ring[:, 0].any() or ring[:, -1].any())


def test_vcycle_matches_pyamg_on_the_same_levels(coarse_problem):
    multigrid, rhs = coarse_problem[2], coarse_problem[3]
    reference = as_pyamg(multigrid).aspreconditioner(cycle="V")
    r = np.random.default_rng(1).normal(size=rhs.size) * multigrid.fine_active
    mine, theirs = multigrid.vcycle(r), reference.matvec(r)
    assert np.abs(mine - theirs).max() < 1e-12 * np.abs(theirs).max()


def test_cg_matches_a_direct_solve_and_stops_as_scaled_cg_does(coarse_problem):
    _, _, multigrid, rhs, box, A, b = coarse_problem
    u = np.zeros(rhs.size)
    iterations, residual = multigrid.cg(rhs, u, 1e-10, 100)
    exact = sla.spsolve(A.tocsc(), b)
    assert np.abs(u[box] - exact).max() < 1e-8 * np.abs(exact).max()
    s = 1.0 / np.sqrt(A.diagonal())
    scaled = np.linalg.norm(s * (b - A @ u[box])) / np.linalg.norm(s * b)
    assert scaled <= 1e-10 and np.isclose(scaled, residual, rtol=1e-6)
    assert np.all(u[np.setdiff1d(np.arange(rhs.size), box)] == 0.0)


@pytest.mark.parametrize("alpha", [0.1, 1.0])
def test_iterations_do_not_grow_as_h_falls(alpha):
    v = star(2000)
    counts = []
    for h in (0.08, 0.04, 0.02, 0.01):
        sol = bulk.solve(v, alpha, robin(v), h=h)
        counts.append(sol.iterations)
    assert max(counts) <= 14, counts
    assert counts[-1] - counts[0] <= 1, counts


def test_fit_kernel_matches_numpy_reference():
    v = star(400)
    g = robin(v)
    sol = bulk.solve(v, ALPHA, g, h=0.07)
    geom = sol.geometry
    assert geom.fraction.min() < 1e-2  # tiny cells, weighted down
    omega = vertex_normals(v)
    omega /= np.hypot(omega[:, 0], omega[:, 1])[:, None]
    mine = reconstruct(geom, sol.u_fv, v, ALPHA, v, omega, g)
    theirs = reconstruct_reference(geom, sol.u_fv, v, ALPHA, v, omega, g)
    assert np.abs(mine - theirs).max() < 1e-12 * np.abs(theirs).max()
    # points off the polygon, other radii and weights
    points = v[::7] - 0.3 * 0.07 * omega[::7]
    args = (geom, sol.u_fv, points, ALPHA, v[::7], omega[::7], g[::7])
    for kw in ({}, {"radius": 2.0, "robin_weight": 3.0, "small": 0.5}):
        mine, theirs = reconstruct(*args, **kw), reconstruct_reference(*args, **kw)
        assert np.abs(mine - theirs).max() < 1e-11 * np.abs(theirs).max()


def test_semidefinite_coarse_levels():
    # Found by a random search over ellipses: the Galerkin product on the 9 x 7 box is
    # singular (two active coarse cells interpolate to the same few fine ones). It is
    # smoothed by Gauss-Seidel, and pseudo-inverted when it is the coarsest.
    a, b, c = 1.1501993799440509, 0.5771065144539325, (-0.03561747277290766,
                                                       0.024889984448848643)
    t = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
    v = np.column_stack([c[0] + a * np.cos(t), c[1] + b * np.sin(t)])
    geom = cut_cells(v, 0.05)
    for max_coarse in (25, 64):
        multigrid, rhs, box = bulk._box_system(geom, 0.1, 1.0, 1.0)
        multigrid = BoxMultigrid(multigrid.shapes[0], max_coarse=max_coarse)
        levels.load(geom.shape[1], geom.i, geom.j, np.ascontiguousarray(geom.apertures),
                     geom.piece_cell, *bulk._robin_and_source(geom, 0.1, 1.0, 1.0),
                     multigrid.data[:multigrid.data_offset[1]], multigrid.fine_active, rhs)
        multigrid.refresh()
        lev = multigrid.shapes.index((9, 7))
        active = multigrid.active[multigrid.cell_offset[lev]:
                                  multigrid.cell_offset[lev + 1]].astype(bool)
        matrix = multigrid.matrix(lev).toarray()[np.ix_(active, active)]
        eigenvalues = np.linalg.eigvalsh(matrix)
        assert eigenvalues.min() < 1e-15 * eigenvalues.max()
        assert (lev == multigrid.n_levels - 1) == (max_coarse == 64)
        r = np.random.default_rng(1).normal(size=rhs.size) * multigrid.fine_active
        mine = multigrid.vcycle(r)
        theirs = as_pyamg(multigrid).aspreconditioner(cycle="V").matvec(r)
        assert np.abs(mine - theirs).max() < 1e-12 * np.abs(theirs).max()
        u = np.zeros(rhs.size)
        iterations, residual = multigrid.cg(rhs, u, 1e-10, 100)
        assert residual <= 1e-10 and iterations <= 14


def transfer_reference(old, u, x, y):
    """Bilinear interpolation of the kept cells' values, renormalised over the kept
    ones among the four nearest centres (the reference of levels.transfer)."""
    fx, fy = (x - old.origin[0]) / old.h - 0.5, (y - old.origin[1]) / old.h - 0.5
    i0, j0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
    total, weight = np.zeros(x.size), np.zeros(x.size)
    for di in (0, 1):
        for dj in (0, 1):
            i, j = i0 + di, j0 + dj
            inside = (i >= 0) & (i < old.shape[0]) & (j >= 0) & (j < old.shape[1])
            cell = np.where(inside, old.index[np.clip(i, 0, old.shape[0] - 1),
                                              np.clip(j, 0, old.shape[1] - 1)], -1)
            w = np.where(cell >= 0, (fx - i0 if di else 1 - (fx - i0))
                         * (fy - j0 if dj else 1 - (fy - j0)), 0.0)
            total += w * u[np.maximum(cell, 0)]
            weight += w
    return np.where(weight > 0, total / np.where(weight > 0, weight, 1.0), 0.0)


def test_warm_start_from_a_moved_polygon():
    v = star(600)
    g = robin(v)
    previous = bulk.solve(v, ALPHA, g, h=0.04)
    moved = 1.0005 * v + np.array([0.0004, -0.0002])  # a time step; the grid moves too
    cold = bulk.solve(moved, ALPHA, g, h=0.04)
    warm = bulk.solve(moved, ALPHA, g, h=0.04, start=previous)
    assert not np.allclose(cold.geometry.origin, previous.geometry.origin)
    assert warm.iterations < cold.iterations
    assert np.abs(warm.u_fv - cold.u_fv).max() < 1e-8 * np.abs(cold.u_fv).max()
    assert np.abs(warm.vertex_u - cold.vertex_u).max() < 1e-8 * np.abs(cold.u_fv).max()
    # the guess: the kernel against the numpy reference, on cells the old grid does
    # and does not cover
    guess = bulk._guess(cold.geometry, previous)
    reference = transfer_reference(previous.geometry, previous.u_fv, cold.x, cold.y)
    assert np.abs(guess - reference).max() < 1e-13
    assert np.median(np.abs(guess - cold.u_fv)) < 1e-2 * np.abs(cold.u_fv).max()
    with pytest.raises(ValueError, match="h ="):
        bulk.solve(moved, ALPHA, g, h=0.05, start=previous)
