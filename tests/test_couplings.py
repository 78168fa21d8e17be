"""The two couplings as objects: exact facts of each across the interface profile
phi = sin(d / epsilon), |d| < pi epsilon / 2."""

import numpy as np
import pytest

from phasetumour.diffuse.couplings import COUPLINGS, coupling
from phasetumour.diffuse.timestep import step_bound

EPS = 0.05


def _profile(n=20001):
    d = np.linspace(-np.pi * EPS / 2, np.pi * EPS / 2, n)
    return d, np.sin(d / EPS)


@pytest.mark.parametrize("name", ["paper", "consistent"])
def test_the_curvature_weight_integrates_the_initial_extension_to_kappa(name):
    d, phi = _profile()
    c = COUPLINGS[name]
    kappa = -1.0 / 1.5
    integrand = c.curvature_weight(phi, EPS) * c.initial_curvature(np.full_like(phi, kappa), phi)
    assert np.trapezoid(integrand, d) == pytest.approx(kappa, rel=1e-7)


def test_the_consistent_forcing_makes_the_profile_a_travelling_wave_of_v_equals_u_over_alpha():
    # phi = sin((d + V t) / eps) with V = u / alpha: eps phi_t = V cos(d / eps), and the
    # rest of the Allen-Cahn operator (b eps phi'' + b phi / eps) vanishes on the profile
    d, phi = _profile()
    alpha, u = 0.1, 0.37
    eps_phi_t = (u / alpha) * np.cos(d / EPS)
    # (sqrt(1 - phi^2) loses digits near |phi| = 1: round-off of 1e-12 there)
    assert np.abs(eps_phi_t - COUPLINGS["consistent"].forcing(u, phi, alpha)).max() < 1e-10
    # the paper's forcing has the same projection on the profile's derivative (the
    # solvability condition of the travelling wave), but is not the profile itself
    paper = COUPLINGS["paper"].forcing(u, phi, alpha)
    assert np.trapezoid((paper - eps_phi_t) * np.cos(d / EPS), d) == pytest.approx(0.0, abs=1e-8)
    assert np.abs(paper - eps_phi_t).max() > 0.2 * u / alpha


def test_bulk_and_step_bounds():
    alpha, b = 0.1, 0.2
    assert COUPLINGS["paper"].bulk_bound(alpha, b, EPS) == pytest.approx(-4 * alpha * b / (np.pi * EPS))
    assert COUPLINGS["consistent"].bulk_bound(alpha, b, EPS) == -np.inf
    assert step_bound(EPS, b, alpha, "paper") == pytest.approx(min(0.5 * EPS**2 / b, 0.3 * alpha * EPS))
    assert step_bound(EPS, b, alpha, COUPLINGS["consistent"]) == pytest.approx(0.5 * EPS**2 / b)
    with pytest.raises(ValueError, match="coupling must be one of 'consistent', 'paper', got 'x'"):
        coupling("x")


def test_the_compiled_root_is_numpys_to_the_bit():
    from phasetumour.diffuse.couplings import _root, scaled_root

    rng = np.random.default_rng(4)
    phi = np.clip(rng.normal(scale=0.8, size=5000), -1.0, 1.0)
    phi[:3] = (-1.0, 1.0, 1.0 + 1e-16)  # the obstacles, and just past one
    u = rng.normal(size=phi.size)
    assert np.array_equal(scaled_root(phi, 1.0, u, 0.3), _root(phi) * u / 0.3)
    assert np.array_equal(scaled_root(phi, 7.0), 7.0 * _root(phi))
    assert scaled_root(phi, 1.0)[:2].tolist() == [0.0, 0.0]
    # a number for u, as the profile tests pass it, and a 2D phi keep numpy's values
    assert np.array_equal(scaled_root(phi, 1.0, 0.37, 0.1), _root(phi) * 0.37 / 0.1)
    grid = phi[:4000].reshape(40, 100)
    assert np.array_equal(scaled_root(grid, 2.0), 2.0 * _root(grid))


def test_the_paper_weight_is_numpys_delta_to_the_bit():
    """The compiled weight of the paper coupling against its numpy formula, on cells and
    on a 2D array (the profile tests pass one)."""
    rng = np.random.default_rng(5)
    phi = np.clip(rng.normal(scale=0.8, size=5000), -1.0, 1.0)
    w = COUPLINGS["paper"].curvature_weight(phi, EPS)
    assert np.array_equal(w, 2.0 / (np.pi * EPS) * (1.0 - phi * phi))
    grid = phi[:4000].reshape(40, 100)
    w2 = COUPLINGS["paper"].curvature_weight(grid, EPS)
    assert w2.shape == grid.shape
    assert np.array_equal(w2, 2.0 / (np.pi * EPS) * (1.0 - grid * grid))
