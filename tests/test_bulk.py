"""Cut-cell bulk solve (``parametric.bulk``); the geometry is tested in test_cutcell.py."""

import numpy as np
import pytest

from parametric import bulk
from parametric.curve import vertex_normals
from parametric.cutcell import cut_cells
from phasetumour.core.model import Model, radial_pressure

ALPHA = 0.5


def star(n, centre=(0.1, 0.05)):
    """Three-lobed star r = 1 + 0.2 cos 3t: non-convex (0.2 > 1/(3^2 + 1))."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = 1.0 + 0.2 * np.cos(3.0 * t)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def circle(n, R):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return R * np.column_stack([np.cos(t), np.sin(t)])


def u_exact(x, y):
    return np.sin(x) * np.cos(0.7 * y) + x**2


def grad_exact(x, y):
    return np.cos(x) * np.cos(0.7 * y) + 2.0 * x, -0.7 * np.sin(x) * np.sin(0.7 * y)


def lap_exact(x, y):
    return -1.49 * np.sin(x) * np.cos(0.7 * y) + 2.0


def robin_data(v, alpha):
    """g = du/dn + u/alpha at the vertices, with the polygon's own (unit) vertex normals."""
    n = vertex_normals(v)
    n /= np.hypot(n[:, 0], n[:, 1])[:, None]
    gx, gy = grad_exact(v[:, 0], v[:, 1])
    return gx * n[:, 0] + gy * n[:, 1] + u_exact(v[:, 0], v[:, 1]) / alpha


def slope(hs, errors):
    return np.polyfit(np.log(hs), np.log(errors), 1)[0]


# Why 8192 vertices and not ~200: linear vertex data g_j = du/dw_j + u_j/alpha cannot
# match the polygon's own Robin data du/dnu_e + u/alpha, whose normal jumps at every
# vertex, so the polygon problem's solution differs from u_exact by O(kappa |sigma|^2).
# Measured on this star at h = 0.005: about 3e-5 extra error with 800 vertices and 1e-6
# with 3200, against a discretisation error of 1e-5; the 5-lobed star r = 1 + 0.3 cos 5t
# with 200 vertices stalls at 2e-3 whatever h.
HS = (0.04, 0.02, 0.01, 0.005)


@pytest.fixture(scope="module")
def star_runs():
    v = star(8192)
    g = robin_data(v, ALPHA)
    runs = []
    for h in HS:
        sol = bulk.solve(v, ALPHA, g, f=lap_exact, h=h)
        runs.append((sol, np.abs(sol.vertex_u - u_exact(v[:, 0], v[:, 1])).max(),
                     np.abs(sol.u - u_exact(sol.x, sol.y)).max()))
    return runs


def test_star_is_non_convex():
    v = star(8192)
    d1 = np.roll(v, -1, axis=0) - v
    d0 = v - np.roll(v, 1, axis=0)
    turn = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]
    assert (turn < 0).any() and (turn > 0).any()


def test_manufactured_vertex_values_second_order(star_runs):
    errors = [e for _, e, _ in star_runs]
    assert errors[-1] < 2e-5
    assert slope(HS, errors) >= 1.8, errors


def test_manufactured_cell_values_second_order(star_runs):
    errors = [e for _, _, e in star_runs]
    assert errors[-1] < 2e-5
    assert slope(HS, errors) >= 1.8, errors
    # tiny cells are present and counted
    assert min(sol.fraction.min() for sol, _, _ in star_runs) < 1e-3


def test_solve_is_well_conditioned(star_runs):
    assert all(sol.iterations <= 25 for sol, _, _ in star_runs)


def test_disc_matches_radial_solution():
    R = 1.5
    model = Model(Q=1.5, alpha=1.0, beta=0.5)
    g = model.Q - model.beta * (-1.0 / R)  # Q - beta kappa, kappa = -1/R
    sol = bulk.solve(circle(1024, R), model.alpha, g, f=1.0, h=0.05)
    exact_boundary = radial_pressure(R, R, model)
    # Regression guards on the measured 1.12e-4 (vertices), 1.14e-4 (cells) and 2.68e-4
    # (boundary pieces) at h = 0.05; the order of the scheme is the star tests' business.
    assert np.abs(sol.vertex_u - exact_boundary).max() < 1.2e-4
    assert np.abs(sol.u - radial_pressure(np.hypot(sol.x, sol.y), R, model)).max() < 1.2e-4
    assert np.abs(sol.boundary_u - exact_boundary).max() < 3e-4
    assert sol.vertex_u.shape == (1024,) and sol.h == 0.05


def test_matrix_symmetric_positive_definite():
    v = star(300)
    geom = cut_cells(v, 0.15)
    A, b = bulk.assemble(geom, ALPHA, robin_data(v, ALPHA), f=lap_exact)
    assert A.shape == (geom.n_cells, geom.n_cells) and b.shape == (geom.n_cells,)
    assert abs(A - A.T).max() == 0.0
    dense = A.toarray()
    assert np.linalg.eigvalsh(dense).min() > 0.0
    off = dense - np.diag(np.diag(dense))
    assert off.max() <= 0.0  # M-matrix


def test_constant_and_callable_source_agree():
    v = circle(200, 1.0)
    a = bulk.solve(v, 1.0, 2.0, f=1.0, h=0.1)
    b = bulk.solve(v, 1.0, 2.0, f=lambda x, y: np.ones_like(x), h=0.1)
    assert np.allclose(a.u, b.u, rtol=0, atol=1e-12)


# Edges on grid lines: each piece must be counted once, in the cell on the inside, even
# where round-off in the cell boxes puts the line just outside that cell.
