"""Each numba kernel against its numpy reference in phasetumour.diffuse.operators."""

import numpy as np
import pytest

from phasetumour.diffuse.allen_cahn import AllenCahn
from phasetumour.diffuse.couplings import COUPLINGS
from phasetumour.diffuse import kernels
from phasetumour.diffuse import operators as reference
from phasetumour.diffuse.operators import (allen_cahn_residual, curvature_extension,
                                           pressure_system, projected_jacobi)
from phasetumour.diffuse.phasefield import delta, initial_phi
from phasetumour.diffuse.pressure import PressureSolver
from phasetumour.grid.refinement import Levels, grid_for_shape

EPS = 0.1


@pytest.fixture(scope="module")
def setting():
    levels = Levels.from_sizes(1.6, 0.05, 0.1, 0.4)
    sdf = lambda x, y: 0.9 - np.hypot(x / 1.2, y)  # noqa: E731
    grid = grid_for_shape(levels, sdf, np.pi * EPS / 2 + 0.1)
    phi = initial_phi(sdf(grid.x, grid.y), EPS)
    rng = np.random.default_rng(1)
    kappa = rng.normal(size=grid.n_cells)
    return grid, phi, kappa


@pytest.mark.parametrize("coupling", ["paper", "consistent"])
def test_pressure_assembly_matches_reference(setting, coupling):
    grid, phi, kappa = setting
    solver = PressureSolver(Q=1.2, alpha=0.7, beta=0.3, epsilon=EPS, coupling=coupling)
    solver.set_grid(grid)
    A, b = solver.assemble(phi, kappa)
    w = COUPLINGS[coupling].curvature_weight(phi, EPS)
    A_ref, b_ref = pressure_system(grid, phi, kappa, w, 1.2, 0.7, 0.3, EPS)
    assert abs(A - A_ref).max() < 1e-14
    assert np.abs(b - b_ref).max() < 1e-15
    assert abs(A - A.T).max() == 0.0


def test_pressure_solve_reaches_its_tolerance(setting):
    grid, phi, kappa = setting
    solver = PressureSolver(Q=1.2, alpha=0.7, beta=0.3, epsilon=EPS, tol=1e-10)
    solver.set_grid(grid)
    u, info = solver.solve(phi, kappa)
    A, b = pressure_system(grid, phi, kappa, delta(phi, EPS), 1.2, 0.7, 0.3, EPS)
    outside = phi <= -1
    u_full = np.linalg.solve(A.toarray(), b)
    assert np.abs(u - np.where(outside, 0.0, u_full)).max() < 1e-7
    assert info.rebuilt and info.iterations > 0
    # Warm start from the solution and the same matrix: (almost) nothing left to do.
    _, again = solver.solve(phi, kappa, u_full)
    assert not again.rebuilt and again.iterations <= 1


@pytest.mark.parametrize("extrapolate", [False, True])
def test_allen_cahn_start_matches_reference(setting, extrapolate):
    """Guess, right-hand side and seed of the swept cells, to the bit; the extrapolation
    leaves [-1, 1] somewhere, so the clipping is exercised."""
    grid, phi_old, _ = setting
    rng = np.random.default_rng(3)
    before = np.clip(phi_old + 0.3 * rng.normal(size=grid.n_cells), -1.0, 1.0)
    forcing = rng.normal(size=grid.n_cells)
    n = grid.n_cells
    got = np.empty(n), np.empty(n), np.empty(n, dtype=np.bool_)
    kernels.allen_cahn_start(phi_old, before, 1.7, extrapolate, grid.area, forcing, 20.0,
                             *got)
    expected = reference.allen_cahn_start(phi_old, before if extrapolate else None, 1.7,
                                          grid.area, forcing, 20.0)
    for g, e in zip(got, expected):
        assert np.array_equal(g, e)
    band = np.abs(phi_old) < 1.0
    assert got[2][band].all() and not got[2][~band].any()
    if extrapolate:
        raw = phi_old + 1.7 * (phi_old - before)
        assert np.abs(raw).max() > 1.0 and np.abs(got[0]).max() == 1.0


def test_masked_copy_is_numpys_masking(setting):
    grid, phi, _ = setting
    u = np.random.default_rng(6).normal(size=grid.n_cells)
    out = np.empty(grid.n_cells)
    kernels.masked_copy(u, phi, out)
    assert np.array_equal(out, np.where(phi <= -1.0, 0.0, u))
    assert 0 < np.count_nonzero(out == 0.0) < grid.n_cells


@pytest.mark.parametrize("case", ["inside", "boundary", "vanished", "near"])
def test_phase_checks_are_the_numpy_tests(setting, case):
    """The step's checks against their numpy expressions, each outcome met once."""
    grid, phi, _ = setting
    rng = np.random.default_rng(4)
    phi = phi.copy()
    margin = np.full(grid.n_cells, 1.0)
    boundary = grid.on_boundary()
    if case == "boundary":
        phi[np.flatnonzero(boundary)[3]] = 0.2
    if case == "vanished":
        phi[:] = -1.0
    if case == "near":
        margin[np.flatnonzero(np.abs(phi) < 1.0)[5]] = 0.01
    old = np.clip(phi + 0.05 * rng.normal(size=grid.n_cells), -1.0, 1.0)
    band = np.abs(phi) < 1.0
    kappa = rng.normal(size=grid.n_cells)
    expected = (bool(np.any(band & boundary)), bool(np.any(phi > -1.0)),
                bool(np.any(margin[band] < 0.1)), float(np.max(np.abs(phi - old))), True)
    assert kernels.phase_checks(phi, old, margin, boundary, 0.1, kappa) == expected
    assert expected[:3] == (case == "boundary", case != "vanished", case == "near")
    # a NaN or an Inf in either field, where the others are the numpy tests' own
    for field, value in (("phi", np.nan), ("kappa", np.inf), ("kappa", -np.inf)):
        bad_phi, bad_kappa = phi.copy(), kappa.copy()
        (bad_phi if field == "phi" else bad_kappa)[7] = value
        assert not kernels.phase_checks(bad_phi, old, margin, boundary, 0.1, bad_kappa)[4]
    huge = np.full(grid.n_cells, 1e308)  # finite, though its sum overflows
    assert kernels.phase_checks(phi, old, margin, boundary, 0.1, huge)[4]


@pytest.mark.parametrize("coupling", ["paper", "consistent"])
def test_projected_sor_matches_projected_jacobi(setting, coupling):
    grid, phi, _ = setting
    u = 2.0 * np.sin(3 * grid.x) - 1.0  # forces both contact sets to appear
    solver = AllenCahn(EPS, b=0.5, alpha=0.5, dt=5e-3, tol=1e-13, coupling=coupling)
    new = solver.step(grid, phi, u)
    ref = projected_jacobi(grid, phi, solver.forcing(u, phi), EPS, 0.5, 5e-3, tol=1e-13)
    assert np.abs(new - ref).max() < 1e-10


@pytest.mark.parametrize("coupling", ["paper", "consistent"])
def test_allen_cahn_solution_satisfies_complementarity(setting, coupling):
    grid, phi, _ = setting
    u = 2.0 * np.sin(3 * grid.x) - 1.0
    dt = 5e-3
    solver = AllenCahn(EPS, b=0.5, alpha=0.5, dt=dt, tol=1e-12, coupling=coupling)
    new = solver.step(grid, phi, u)
    r = allen_cahn_residual(grid, new, phi, solver.forcing(u, phi), EPS, 0.5, dt)
    free, top, bottom = np.abs(new) < 1, new == 1.0, new == -1.0
    assert free.sum() > 50 and top.sum() > 50 and bottom.sum() > 50
    # The residual's scale: a change tol in phi moves r by about (eps/dt + 4 b eps/h^2) tol.
    scale = (EPS / dt + 4 * 0.5 * EPS / grid.h.min() ** 2) * 1e-12 * 10
    assert np.abs(r[free]).max() < scale
    assert r[top].max() <= scale
    assert r[bottom].min() >= -scale
    assert np.abs(new).max() <= 1.0


def test_diffuse_measures_match_the_reference(setting):
    from phasetumour.diffuse.kernels import diffuse_measures
    from phasetumour.diffuse.phasefield import measures

    grid, phi, kappa = setting
    area, perimeter, u_min = diffuse_measures(phi, grid.area, EPS, kappa)
    ref_area, ref_perimeter, _ = measures(phi, grid.area, EPS)
    assert area == pytest.approx(ref_area, rel=1e-13)
    assert perimeter == pytest.approx(ref_perimeter, rel=1e-13)
    assert u_min == kappa[phi >= 1.0].min()
    assert np.isnan(diffuse_measures(np.full(3, -1.0), np.ones(3), EPS, np.zeros(3))[2])


@pytest.mark.parametrize("coupling", ["paper", "consistent"])
def test_curvature_extension_matches_reference(setting, coupling):
    """The extension in one compiled pass against the numpy expression, with the step's
    own forcing passed (the stepper's way) and with it computed again; a pressure
    changed in place after the step is seen when the forcing is not passed."""
    grid, phi, kappa = setting
    u = 2.0 * np.sin(3 * grid.x) - 1.0
    solver = AllenCahn(EPS, b=0.5, alpha=0.5, dt=5e-3, coupling=coupling)
    new = solver.step(grid, phi, u)
    forcing = COUPLINGS[coupling].forcing(u, phi, 0.5)
    expected = curvature_extension(new, phi, forcing, kappa, EPS, 5e-3, 0.5)
    band = np.abs(new) < 1
    assert band.any() and not band.all()
    assert np.array_equal(solver.last_forcing, forcing)
    assert np.array_equal(solver.curvature(new, phi, u, kappa,
                                           forcing=solver.last_forcing), expected)
    assert np.array_equal(solver.curvature(new, phi, u, kappa), expected)
    u *= 3.0
    tripled = curvature_extension(new, phi, 3.0 * forcing, kappa, EPS, 5e-3, 0.5)
    assert np.allclose(solver.curvature(new, phi, u, kappa), tripled, rtol=1e-12)
    assert not np.allclose(tripled, expected)
