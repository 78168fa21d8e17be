"""Front-tracking geometry, the Dziuk front step and vertex spacing (docs/design.md §6)."""

import numpy as np
import pytest
import shapely

from parametric import curve, front, spacing


def circle(n, radius=1.0, jitter=0.0, seed=0):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    if jitter:
        t = t + np.random.default_rng(seed).uniform(-jitter, jitter, n) * 2 * np.pi / n
    return radius * np.column_stack((np.cos(t), np.sin(t))), t


def ellipse(n, a=2.0, b=1.0):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    X = np.column_stack((a * np.cos(t), b * np.sin(t)))
    normal = np.column_stack((b * np.cos(t), a * np.sin(t)))
    normal /= np.hypot(normal[:, 0], normal[:, 1])[:, None]
    kappa = -a * b / (a**2 * np.sin(t) ** 2 + b**2 * np.cos(t) ** 2) ** 1.5
    return X, normal, kappa


def star(n, amplitude=0.4, petals=5):
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = 1.0 + amplitude * np.cos(petals * t)
    return np.column_stack((r * np.cos(t), r * np.sin(t)))


# --------------------------------------------------------------------------- curve


def test_circle_area_perimeter_exact_polygon():
    X, _ = circle(64, radius=2.0)
    n = 64
    assert curve.area(X) == pytest.approx(0.5 * n * 4.0 * np.sin(2 * np.pi / n), rel=1e-13)
    assert curve.perimeter(X) == pytest.approx(2 * n * 2.0 * np.sin(np.pi / n), rel=1e-13)
    assert curve.lumped_lengths(X).sum() == pytest.approx(curve.perimeter(X), rel=1e-13)
    assert curve.edge_lengths(X).shape == (n,)


def test_ellipse_area_perimeter_converge():
    from scipy.special import ellipe

    a, b = 2.0, 1.0
    exact_perimeter = 4 * a * ellipe(1 - (b / a) ** 2)
    errors = []
    for n in (100, 200, 400):
        X, _, _ = ellipse(n, a, b)
        errors.append((abs(curve.area(X) / (np.pi * a * b) - 1),
                       abs(curve.perimeter(X) / exact_perimeter - 1)))
    errors = np.array(errors)
    assert errors[-1].max() < 1e-4
    rates = np.log2(errors[:-1] / errors[1:])
    assert np.all(rates > 1.9)


def test_orientation_and_normals_outward():
    X, normal, _ = ellipse(200)
    assert curve.is_counter_clockwise(X)
    assert not curve.is_counter_clockwise(X[::-1])
    assert curve.area(X[::-1]) == pytest.approx(-curve.area(X))
    nu = curve.edge_normals(X)
    assert np.allclose(np.hypot(nu[:, 0], nu[:, 1]), 1.0)
    mid = 0.5 * (X + np.roll(X, -1, axis=0))
    assert np.all(np.einsum("ij,ij->i", nu, mid) > 0)  # outward for a star-shaped set
    assert np.allclose(np.einsum("ij,ij->i", nu, curve.edge_vectors(X)), 0.0)


def test_vertex_normals_match_exact_normal():
    errors = []
    for n in (100, 200, 400):
        X, normal, _ = ellipse(n)
        omega = curve.vertex_normals(X)
        errors.append(np.abs(omega - normal).max())
    errors = np.array(errors)
    assert errors[-1] < 1e-3
    assert np.all(np.log2(errors[:-1] / errors[1:]) > 1.9)
    # regular polygon: |omega| = cos(pi/N), the paper's weighted normal is not unit
    X, t = circle(50)
    omega = curve.vertex_normals(X)
    assert np.allclose(np.hypot(omega[:, 0], omega[:, 1]), np.cos(np.pi / 50))
    assert np.allclose(omega / np.cos(np.pi / 50), X)


def test_vertex_normal_definition():
    X = star(37)
    ell = curve.edge_lengths(X)
    nu = curve.edge_normals(X)
    expected = ((np.roll(nu, 1, axis=0) * np.roll(ell, 1)[:, None] + nu * ell[:, None])
                / (np.roll(ell, 1) + ell)[:, None])
    assert np.allclose(curve.vertex_normals(X), expected)


def test_curvature_circle_sign_and_exactness():
    X, _ = circle(40, radius=2.0, jitter=0.4)
    assert np.allclose(curve.curvature(X), -0.5, rtol=1e-12)
    X, _ = circle(200, radius=2.0)
    assert np.allclose(curve.curvature(X, method="angle"), -0.5, rtol=1e-4)
    # a concave vertex has positive curvature
    Y = star(200)
    k = curve.curvature(Y)
    assert k[0] < 0 and k[20] > 0  # petal tip at theta = 0, valley at theta = pi/5


@pytest.mark.parametrize("method", ["circle", "angle"])
def test_curvature_converges_on_ellipse(method):
    errors = []
    for n in (100, 200, 400):
        X, _, kappa = ellipse(n)
        errors.append(np.abs(curve.curvature(X, method=method) - kappa).max())
    errors = np.array(errors)
    assert errors[-1] < 5e-3
    assert np.all(np.log2(errors[:-1] / errors[1:]) > 1.8)


def test_turning_angles_sum_to_two_pi():
    assert curve.turning_angles(star(300)).sum() == pytest.approx(2 * np.pi)


def test_self_intersects():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eight = np.column_stack((np.cos(t), np.sin(t) * np.cos(t)))
    assert curve.self_intersects(eight)
    assert not curve.self_intersects(star(500))
    assert not curve.self_intersects(circle(3)[0])
    bad = star(100)
    bad[10] = np.nan
    assert curve.self_intersects(bad)


# --------------------------------------------------------------------------- front


def test_cyclic_solver_matches_dense():
    rng = np.random.default_rng(1)
    for n in (3, 4, 11, 100):
        diag = rng.uniform(3, 5, n)
        off = -rng.uniform(0.2, 1, n)
        A = np.diag(diag)
        for j in range(n):
            A[j, (j + 1) % n] += off[j]
            A[(j + 1) % n, j] += off[j]
        rhs = rng.normal(size=(n, 2))
        assert np.allclose(A @ front.solve_cyclic_spd(diag, off, rhs), rhs, atol=1e-12)
        assert np.allclose(A @ front.solve_cyclic_spd(diag, off, rhs[:, 0]), rhs[:, 0],
                           atol=1e-12)


def test_front_step_satisfies_scheme():
    X = star(60)
    rng = np.random.default_rng(2)
    u = rng.uniform(0.5, 1.5, 60)
    alpha, b, dt = 0.7, 0.3, 1e-2
    Xp = front.front_step(X, u, alpha, b, dt)
    ell = curve.edge_lengths(X)
    ellm = np.roll(ell, 1)
    L = curve.lumped_lengths(X)
    lhs = (L[:, None] * (Xp - X) / dt
           + b * ((Xp - np.roll(Xp, 1, axis=0)) / ellm[:, None]
                  - (np.roll(Xp, -1, axis=0) - Xp) / ell[:, None]))
    rhs = (L / alpha * u)[:, None] * curve.vertex_normals(X)
    assert np.allclose(lhs, rhs, atol=1e-10)
    # b = 0: explicit normal motion
    X0 = front.front_step(X, u, alpha, 0.0, dt)
    assert np.allclose(X0, X + dt / alpha * u[:, None] * curve.vertex_normals(X))


def _curvature_flow(n, dt, t_end=0.3, b=1.0):
    X, _ = circle(n)
    for _ in range(int(round(t_end / dt))):
        X = front.front_step(X, 0.0, 1.0, b, dt)
    return np.sqrt(curve.area(X) / np.pi) / np.sqrt(1.0 - 2 * b * t_end) - 1.0


def test_circle_curvature_flow():
    errors = [_curvature_flow(400, dt) for dt in (1e-3, 5e-4, 2.5e-4)]
    assert abs(errors[-1]) < 1e-3
    # backward Euler: first order in dt
    assert errors[0] / errors[1] > 1.7 and errors[1] / errors[2] > 1.7
    # the polygon stays a regular polygon
    X, _ = circle(100)
    for _ in range(50):
        X = front.front_step(X, 0.0, 1.0, 1.0, 1e-3)
    r = np.hypot(X[:, 0], X[:, 1])
    assert np.ptp(r) < 1e-12


def test_step_curvature_circle():
    R = 1.5
    X, _ = circle(300, radius=R)
    dt = 1e-4
    for u in (0.0, 2.0):
        Xp = front.front_step(X, u, 0.5, 0.8, dt)
        kappa = front.step_curvature(X, Xp, u, 0.5, 0.8, dt, 0.5, 0.3)
        assert np.allclose(kappa, -1.0 / R, rtol=1e-3)
    assert np.all(front.step_curvature(X, X, 1.0, 1.0, 0.0, dt) == 0.0)
    with pytest.raises(ValueError):
        front.step_curvature(X, Xp, 0.0, 0.5, 0.8, dt, 0.5, 0.5)


# --------------------------------------------------------------------------- spacing


def test_respace_insert_keeps_circle():
    X, t = circle(100)
    h = curve.edge_lengths(X)[0]
    Y, (v,) = spacing.respace(X, h / 4, values=(np.cos(t),))
    assert len(Y) == 400
    assert np.abs(np.hypot(Y[:, 0], Y[:, 1]) - 1).max() < 1e-12
    # midpoint insertion would keep the 100-gon's deficit, 6.6e-4
    assert abs(curve.area(Y) / np.pi - 1) < 1e-4
    theta = np.arctan2(Y[:, 1], Y[:, 0])
    assert np.abs(v - np.cos(theta)).max() < h**2 / 8 * 1.01
    ell = curve.edge_lengths(Y) / (h / 4)
    assert ell.min() >= 0.5 and ell.max() <= 1.6
    assert curve.is_counter_clockwise(Y)


def test_respace_remove_keeps_circle():
    X, t = circle(400, jitter=0.3)
    target = 4 * 2 * np.pi / 400
    Y, (v,) = spacing.respace(X, target, values=(np.sin(t),))
    ell = curve.edge_lengths(Y) / target
    assert ell.min() >= 0.5 and ell.max() <= 1.6
    assert np.abs(np.hypot(Y[:, 0], Y[:, 1]) - 1).max() < 1e-12
    assert np.abs(v - np.sin(np.arctan2(Y[:, 1], Y[:, 0]))).max() < 1e-3
    assert spacing.respace(X, 2 * np.pi / 400, band=(0.01, 100)).shape == X.shape
    with pytest.raises(ValueError):
        spacing.respace(X, target, band=(0.8, 1.2))


def test_redistribute_tangential():
    X, t = circle(200, jitter=0.4)
    before = curve.edge_lengths(X)
    Y, (v,) = spacing.redistribute(X, 10, values=(np.cos(t),))
    after = curve.edge_lengths(Y)
    assert np.abs(np.hypot(Y[:, 0], Y[:, 1]) - 1).max() < 1e-12
    assert after.std() < 0.1 * before.std()
    assert np.abs(v - np.cos(np.arctan2(Y[:, 1], Y[:, 0]))).max() < 1e-3
    E, _, _ = ellipse(300)
    F = spacing.redistribute(E + 0.0, 20)
    assert np.abs((F[:, 0] / 2) ** 2 + F[:, 1] ** 2 - 1).max() < 1e-4
    assert curve.area(F) == pytest.approx(curve.area(E), rel=1e-4)


def test_star_driven_outward_keeps_band():
    """A strongly non-convex front grows fingers; spacing stays in its band."""
    X = star(400)
    assert not curve.self_intersects(X)
    target = curve.perimeter(X) / 400
    alpha, b, dt = 1.0, 0.05, 2e-3
    area0 = curve.area(X)
    swept = respaced = stepped = 0.0
    for _ in range(300):
        theta = np.arctan2(X[:, 1], X[:, 0])
        u = 1.0 + 0.5 * np.cos(5 * theta)
        Xn = front.front_step(X, u, alpha, b, dt)
        step_swept = shapely.Polygon(X).symmetric_difference(shapely.Polygon(Xn)).area
        before = curve.area(Xn)
        stepped += before - curve.area(X)
        Xn, (u_new,) = spacing.respace(Xn, target, values=(u,))
        change = abs(curve.area(Xn) - before)
        assert change <= step_swept
        assert len(u_new) == len(Xn)
        swept += step_swept
        respaced += change
        ell = curve.edge_lengths(Xn) / target
        assert ell.min() >= 0.5 and ell.max() <= 1.6
        X = Xn
    assert not curve.self_intersects(X)
    assert curve.is_counter_clockwise(X)
    # respacing adds or removes a tiny fraction of what the front sweeps
    assert respaced < 2e-3 * swept
    assert abs(curve.area(X) - area0 - stepped) <= respaced + 1e-12
    assert curve.area(X) > 2.5 * area0


def test_respace_cuts_small_loop_keeps_topology_change():
    X, t = circle(100)
    X[[10, 11]] = X[[11, 10]]  # a grid-scale swallowtail: edges 9 and 11 cross
    assert curve.self_intersects(X)
    h = curve.edge_lengths(circle(100)[0])[0]
    Y, (v,) = spacing.respace(X, h, values=(t,))
    assert not curve.self_intersects(Y)
    assert len(Y) == 99
    assert np.all(np.isfinite(v))
    # a figure eight is a real crossing of far-apart parts: not repaired
    s = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eight = np.column_stack((np.cos(s), np.sin(s) * np.cos(s)))
    assert curve.self_intersects(spacing.respace(eight, curve.perimeter(eight) / 200))


def test_respace_removes_needle():
    X, _ = circle(100)
    X[10] *= 0.5  # an inward needle, turning by almost pi
    assert np.abs(curve.turning_angles(X)).max() > 2.6
    Y = spacing.respace(X, 2 * np.pi / 100)
    assert np.abs(curve.turning_angles(Y)).max() < 0.5
    assert np.abs(np.hypot(Y[:, 0], Y[:, 1]) - 1).max() < 1e-12


def test_long_noisy_run_stays_simple():
    """Small b and noisy vertex velocities: corners form, the polygon stays simple."""
    rng = np.random.default_rng(3)
    X = star(300)
    target = curve.perimeter(X) / 300
    kappa = curve.curvature(X)
    b, dt = 0.002, 2e-3
    for _ in range(600):
        theta = np.arctan2(X[:, 1], X[:, 0])
        u = 1.0 + 0.5 * np.cos(5 * theta) + 0.3 * rng.normal(size=len(X))
        Xn = front.front_step(X, u, 1.0, b, dt)
        kappa = front.step_curvature(X, Xn, u, 1.0, b, dt)
        X, (kappa,) = spacing.respace(Xn, target, values=(kappa,))
        assert len(kappa) == len(X)
        assert not curve.self_intersects(X)
    ell = curve.edge_lengths(X) / target
    assert ell.min() >= 0.5 and ell.max() <= 1.6
    assert curve.is_counter_clockwise(X)
