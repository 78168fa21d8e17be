"""Exact solutions of the model: radial growth, pressure, stability, mass balance."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phasetumour.core.model import (
    Model,
    mass_balance_rhs,
    mode_growth_rate,
    planar_front,
    radial_pressure,
    radial_radius,
    steady_circle_stable,
    steady_radius,
)


def test_model_b_and_validation():
    m = Model(Q=1.5, alpha=1.0, beta=0.1, gamma=0.25)
    assert m.b == pytest.approx(0.35)
    assert Model(1.0, 1.0, 0.3).gamma == 0.0
    with pytest.raises(ValueError):
        Model(Q=1.0, alpha=0.0, beta=0.1)
    with pytest.raises(ValueError):
        Model(Q=1.0, alpha=1.0, beta=-0.1)


def test_radial_radius_closed_form_matches_ode():
    m = Model(Q=1.5, alpha=1.0, beta=0.1)
    t = np.linspace(0.0, 6.0, 25)
    for R0 in (0.5, 1.5, 5.0):
        ode = solve_ivp(lambda _, R: m.Q - R / 2, (0, 6), [R0], t_eval=t,
                        rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(radial_radius(t, R0, m), ode.y[0], rtol=1e-10)
    assert radial_radius(0.0, 1.2, m) == 1.2
    assert radial_radius(1e9, 1.2, m) == pytest.approx(2 * m.Q)


def test_radial_radius_tiny_gamma_goes_through_ode_and_matches_closed_form():
    t = np.array([3.0, 0.0, 0.7, 10.0, 2.0])  # unsorted on purpose
    exact = radial_radius(t, 0.4, Model(1.5, 1.0, 0.1))
    numeric = radial_radius(t, 0.4, Model(1.5, 1.0, 0.1, gamma=1e-13))
    assert numeric.shape == t.shape
    np.testing.assert_allclose(numeric, exact, rtol=1e-9)


def _t_of_R(R, R0, Q, gamma):
    """Exact inverse t(R) of R' = Q - R/2 - gamma/R = -((R - Q)^2 + 2 gamma - Q^2) / (2R)."""
    disc = Q * Q - 2 * gamma
    if disc > 0:
        sp, sm = Q + np.sqrt(disc), Q - np.sqrt(disc)

        def prim(r):
            return -2 / (sp - sm) * (sp * np.log(np.abs(r - sp)) - sm * np.log(np.abs(r - sm)))
    else:
        w = np.sqrt(-disc)

        def prim(r):
            return -(np.log((r - Q) ** 2 + w * w) + 2 * Q / w * np.arctan((r - Q) / w))
    return prim(R) - prim(R0)


@pytest.mark.parametrize("Q, gamma, R0", [(1.5, 0.3, 0.8), (1.5, 0.3, 4.0), (0.5, 0.5, 2.0)])
def test_radial_radius_gamma_exact_inverse(Q, gamma, R0):
    m = Model(Q, 1.0, 0.2, gamma)
    t = np.linspace(0.0, 2.0, 9)
    R = radial_radius(t, R0, m)
    ok = np.isfinite(R)
    assert ok.sum() >= 3
    np.testing.assert_allclose(_t_of_R(R[ok], R0, Q, gamma), t[ok], atol=1e-7)


def test_radial_radius_extinction_gives_nan():
    Q, gamma, R0 = 0.5, 0.5, 2.0  # Q^2 < 2 gamma: every circle shrinks to a point
    m = Model(Q, 1.0, 0.0, gamma)
    T = _t_of_R(0.0, R0, Q, gamma)
    R = radial_radius(np.array([0.0, 0.5 * T, 0.999 * T, 1.001 * T, 3 * T]), R0, m)
    assert np.all(np.isfinite(R[:3])) and np.all(np.isnan(R[3:]))
    assert R[2] < 0.1
    assert np.isnan(radial_radius(3 * T, R0, m))


def test_radial_radius_rejects_negative_time():
    with pytest.raises(ValueError):
        radial_radius(-1.0, 1.0, Model(1.0, 1.0, 0.1))


@pytest.mark.parametrize("alpha, beta, gamma", [(1.0, 0.1, 0.0), (0.3, 2.0, 0.0), (1.0, 0.5, 0.4)])
def test_radial_pressure_pde_robin_and_velocity(alpha, beta, gamma):
    m = Model(1.5, alpha, beta, gamma)
    R0 = 1.2
    h = 1e-4
    r = np.linspace(0.3, 1.0, 8)
    u = lambda r, R: radial_pressure(r, R, m)  # noqa: E731
    # Laplacian in polar coordinates: u'' + u'/r = 1.
    lap = (u(r + h, R0) - 2 * u(r, R0) + u(r - h, R0)) / h**2 \
        + (u(r + h, R0) - u(r - h, R0)) / (2 * h * r)
    np.testing.assert_allclose(lap, 1.0, atol=1e-6)
    # Robin condition with kappa = -1/R: u'(R) + u(R)/alpha - beta/R = Q.
    du = (u(R0 + h, R0) - u(R0 - h, R0)) / (2 * h)
    assert du + u(R0, R0) / alpha - beta / R0 == pytest.approx(m.Q, abs=1e-8)
    # Velocity law V = u/alpha + (beta + gamma) kappa equals dR/dt of radial_radius.
    t0, dt = 0.4, 1e-4
    R = radial_radius(np.array([t0 - dt, t0, t0 + dt]), R0, m)
    dRdt = (R[2] - R[0]) / (2 * dt)
    assert u(R[1], R[1]) / alpha - m.b / R[1] == pytest.approx(dRdt, abs=1e-7)


def test_growth_rate_paper_formula_and_special_modes():
    m = Model(Q=1.0, alpha=0.68, beta=1.0)
    s = 2.0
    n = np.arange(0, 8)
    expected = (n - 1) / (2 * s**2) * (s**3 - 2 * 0.68 * n * (n + 1)) / (s + n * 0.68)
    np.testing.assert_allclose(mode_growth_rate(n, s, m), expected, rtol=1e-14)
    for gamma in (0.0, 0.2):
        mg = Model(1.0, 0.5, 0.3, gamma)
        for s in (0.7, 2.0):
            assert mode_growth_rate(1, s, mg) == pytest.approx(0.0, abs=1e-15)  # translation
            # Mode 0 changes the radius: its rate is d/dR (Q - R/2 - gamma/R).
            assert mode_growth_rate(0, s, mg) == pytest.approx(-0.5 + gamma / s**2)


def test_paper_stability_figure_parameters_straddle_the_criterion():
    stable, unstable = Model(1.0, 0.68, 1.0), Model(1.0, 0.65, 1.0)
    assert steady_circle_stable(stable) and not steady_circle_stable(unstable)
    n = np.arange(2, 40)
    lam = mode_growth_rate(n, 2.0, unstable)
    assert lam[0] > 0 and np.all(lam[1:] < 0)  # n = 2 is the only unstable mode


@pytest.mark.parametrize("gamma", [0.0, 0.1, 0.3])
def test_stability_criterion_agrees_with_mode_rates(gamma):
    n = np.arange(2, 200)
    for Q in (0.8, 1.0, 1.5):
        for alpha in (0.05, 0.3, 0.65, 0.68, 2.0):
            for beta in (0.0, 0.1, 1.0, 3.0):
                m = Model(Q, alpha, beta, gamma)
                s = steady_radius(m)
                assert Q - s / 2 - gamma / s == pytest.approx(0.0, abs=1e-12)
                assert steady_circle_stable(m) == bool(np.all(mode_growth_rate(n, s, m) < 0))
    assert steady_radius(Model(1.0, 1.0, 1.0)) == 2.0
    assert not steady_circle_stable(Model(0.5, 1.0, 1.0, gamma=0.2))  # no steady circle


def test_mass_balance_on_the_circle():
    for gamma in (0.0, 0.3):
        m = Model(1.5, 1.0, 0.1, gamma)
        t0, dt, R0 = 0.5, 1e-4, 0.9
        R = radial_radius(np.array([t0 - dt, t0, t0 + dt]), R0, m)
        dA = np.pi * (R[2] ** 2 - R[0] ** 2) / (2 * dt)
        rhs = mass_balance_rhs(np.pi * R[1] ** 2, 2 * np.pi * R[1], m)
        assert rhs == pytest.approx(dA, rel=1e-7)
    assert mass_balance_rhs(2.0, 3.0, Model(1.0, 1.0, 0.0, 0.5), curvature_integral=-1.0) == 0.5


def test_planar_front():
    t = np.linspace(0, 3, 7)
    s = planar_front(t, 0.4, 1.5)
    assert s[0] == pytest.approx(0.4)
    h = 1e-5
    ds = (planar_front(t + h, 0.4, 1.5) - planar_front(t - h, 0.4, 1.5)) / (2 * h)
    np.testing.assert_allclose(ds, 1.5 - s, atol=1e-9)
