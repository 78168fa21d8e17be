"""Initial shapes: signed distance, closest-point curvature, polygons, areas."""

import numpy as np
import pytest
from matplotlib.path import Path
from scipy.spatial import cKDTree

from phasetumour.shapes import (
    Circle,
    Circles,
    Ellipse,
    PerturbedEllipse,
    Polar,
    make_shape,
)

RNG = np.random.default_rng(12345)


def brute_signed_distance(shape, px, py, n=2**16):
    """Distance to a very dense polyline (nearest vertex, then its two segments), sign
    from a point-in-polygon test: independent of the shapes' own foot-point search."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    cx, cy, *_ = shape.curve(t)
    poly = np.column_stack([cx, cy])
    _, idx = cKDTree(poly).query(np.column_stack([px, py]))
    p = np.column_stack([px, py])
    best = np.full(len(px), np.inf)
    for nb in ((idx - 1) % n, (idx + 1) % n):
        a, b = poly[idx], poly[nb]
        ab = b - a
        s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        best = np.minimum(best, np.hypot(*(a + s[:, None] * ab - p).T))
    inside = Path(poly[:: n // 8192]).contains_points(p)
    return np.where(inside, best, -best)


def random_points(shape, k=1500, pad=0.6):
    xmin, xmax, ymin, ymax = shape.bounding_box()
    return (RNG.uniform(xmin - pad, xmax + pad, k), RNG.uniform(ymin - pad, ymax + pad, k))


def near_boundary_points(shape, k=500, spread=0.05):
    t = RNG.uniform(0, 2 * np.pi, k)
    cx, cy, *_ = shape.curve(t)
    return cx + RNG.normal(0, spread, k), cy + RNG.normal(0, spread, k)


def shoelace(poly):
    x, y = poly.T
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


# -- circle -----------------------------------------------------------------------

def test_circle_exact():
    c = Circle(1.5, center=(0.2, -0.3))
    x = np.array([[0.2, 1.7], [3.2, 0.2]])
    y = np.array([[-0.3, -0.3], [-0.3, 0.9]])
    np.testing.assert_allclose(c.signed_distance(x, y), [[1.5, 0.0], [-1.5, 0.3]], atol=1e-15)
    assert c.closest_curvature(x, y).shape == (2, 2)
    np.testing.assert_allclose(c.closest_curvature(x, y), -1 / 1.5)
    np.testing.assert_allclose(c.curvature(np.linspace(0, 6, 5)), -1 / 1.5)
    assert c.area() == pytest.approx(np.pi * 2.25)
    assert c.perimeter() == pytest.approx(3 * np.pi)
    assert c.bounding_box() == pytest.approx((-1.3, 1.7, -1.8, 1.2))
    px, py = random_points(c, 300)
    np.testing.assert_allclose(c.signed_distance(px, py), brute_signed_distance(c, px, py),
                               atol=1e-8)


# -- ellipse ----------------------------------------------------------------------

@pytest.mark.parametrize("semi_axes", [(2.0, 1.0), (0.6, 1.8), (1.0, 0.999)])
def test_ellipse_signed_distance_against_brute_force(semi_axes):
    e = Ellipse(semi_axes, center=(0.3, -0.2))
    px, py = (np.concatenate(v) for v in zip(random_points(e), near_boundary_points(e)))
    d = e.signed_distance(px, py)
    assert np.abs(d - brute_signed_distance(e, px, py)).max() < 1e-6


def test_ellipse_centre_and_axes():
    a, b = 2.0, 1.0
    e = Ellipse((a, b))
    c = (a * a - b * b) / a  # the medial axis is |x| <= c on the major axis
    x = np.array([0.0, 0.5, -1.2, 1.6, 1.9, 2.5, 0.0, 0.0, 0.0])
    y = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4, -1.0, 3.0])
    x0 = np.abs(x[:3])
    exact = np.concatenate([
        b * np.sqrt(1 - x0**2 / (a * a - b * b)),   # inside, on the medial axis
        a - np.abs(x[3:5]),                         # inside, beyond the medial axis
        [-0.5, 0.6, 0.0, -2.0],
    ])
    assert np.all(np.abs(x[3:5]) >= c)
    np.testing.assert_allclose(e.signed_distance(x, y), exact, atol=1e-13)
    # Swapped axes give the transposed answers.
    np.testing.assert_allclose(Ellipse((b, a)).signed_distance(y, x), exact, atol=1e-13)


def test_ellipse_curvature_at_axis_points():
    a, b = 2.0, 0.8
    e = Ellipse((a, b), center=(1.0, 1.0))
    x = 1.0 + np.array([a, -a, 0.0, 0.0, a + 0.3, 0.0])
    y = 1.0 + np.array([0.0, 0.0, b, -b, 0.0, -b - 0.5])
    expected = [-a / b**2, -a / b**2, -b / a**2, -b / a**2, -a / b**2, -b / a**2]
    np.testing.assert_allclose(e.closest_curvature(x, y), expected, rtol=1e-12)
    np.testing.assert_allclose(e.curvature([0.0, np.pi / 2]), [-a / b**2, -b / a**2])


def test_ellipse_degenerate_is_circle_and_exact_measures():
    e = Ellipse((1.3, 1.3), center=(0.5, 0.0))
    c = Circle(1.3, center=(0.5, 0.0))
    px, py = random_points(c, 200)
    np.testing.assert_allclose(e.signed_distance(px, py), c.signed_distance(px, py), atol=1e-14)
    np.testing.assert_allclose(e.closest_curvature(px, py), -1 / 1.3)
    e = Ellipse((2.0, 1.0))
    assert e.area() == pytest.approx(2 * np.pi)
    assert e.perimeter() == pytest.approx(9.688448220547675, rel=1e-13)
    poly = e.polygon(20000)
    assert np.sum(np.hypot(*(np.roll(poly, -1, 0) - poly).T)) == pytest.approx(e.perimeter(),
                                                                               rel=1e-8)


def test_gradient_of_signed_distance_has_unit_length():
    h = 1e-5
    for shape in (Ellipse((2.0, 1.0)), PerturbedEllipse((2.0, 1.0), (0, 0), 0.1, 5),
                  Polar(1.0, (0.0, 0.0), [[3, 0.1, 0.05]])):
        # Outside and in a thin inner band: away from the medial axis.
        px, py = near_boundary_points(shape, 300, spread=0.1)
        d = shape.signed_distance(px, py)
        keep = (d < 0.08) & (np.abs(d) > 1e-3)
        px, py = px[keep], py[keep]
        gx = (shape.signed_distance(px + h, py) - shape.signed_distance(px - h, py)) / (2 * h)
        gy = (shape.signed_distance(px, py + h) - shape.signed_distance(px, py - h)) / (2 * h)
        np.testing.assert_allclose(np.hypot(gx, gy), 1.0, atol=1e-6)


# -- polygons ---------------------------------------------------------------------

@pytest.mark.parametrize("shape", [
    Circle(1.0, (0.5, 0.5)),
    Ellipse((2.0, 1.0), (0.0, 1.0)),
    Polar(1.0, (0.0, 0.0), [[3, 0.1, 0.05], [5, 0.0, 0.04]]),
    PerturbedEllipse((2.0, 1.0), (0.0, 0.0), 0.1, 6),
])
def test_polygon_ccw_and_area_converges(shape):
    errors = []
    for n in (32, 64, 128, 256):
        poly = shape.polygon(n)
        assert poly.shape == (n, 2)
        area = shoelace(poly)
        assert area > 0  # counter-clockwise
        errors.append(abs(area - shape.area()))
    errors = np.array(errors)
    assert np.all(errors[1:] < errors[:-1])
    assert errors[-1] / errors[-2] < 0.3  # second order: ratio ~ 1/4
    assert errors[-1] < 2e-3 * shape.area()
    # Vertices lie on the curve.
    np.testing.assert_allclose(shape.signed_distance(*poly.T), 0.0, atol=1e-10)


def test_polygon_is_arc_length_spaced():
    a, b = 3.0, 0.5
    e = Ellipse((a, b))
    poly = e.polygon(200)
    # Arc length between consecutive vertices, from their eccentric angles.
    theta = np.unwrap(np.arctan2(poly[:, 1] / b, poly[:, 0] / a))
    theta = np.append(theta, theta[0] + 2 * np.pi)
    s = np.linspace(0, 1, 201)[:, None]
    arcs = []
    for t0, t1 in zip(theta[:-1], theta[1:]):
        t = t0 + s * (t1 - t0)
        arcs.append(np.trapezoid(np.hypot(a * np.sin(t), b * np.cos(t)), t, axis=0)[0])
    np.testing.assert_allclose(arcs, e.perimeter() / 200, rtol=1e-4)


# -- perturbed shapes -------------------------------------------------------------

@pytest.mark.parametrize("shape", [
    Polar(1.0, (0.2, -0.1), [[3, 0.1, 0.05], [5, 0.0, 0.04]]),
    PerturbedEllipse((2.0, 1.0), (0.0, 0.0), 0.1, 6),
    PerturbedEllipse((0.8, 1.5), (1.0, 0.0), -0.08, 3),
])
def test_parametric_signed_distance_against_brute_force(shape):
    px, py = (np.concatenate(v) for v in zip(random_points(shape), near_boundary_points(shape)))
    d = shape.signed_distance(px, py)
    assert np.abs(d - brute_signed_distance(shape, px, py)).max() < 1e-4


def test_parametric_curve_derivatives_and_curvature():
    shape = PerturbedEllipse((2.0, 1.0), (0.3, 0.0), 0.1, 6)
    t, h = np.linspace(0.1, 6.2, 37), 1e-5
    x, y, x1, y1, x2, y2 = shape.curve(t)
    xp, yp, x1p, y1p, *_ = shape.curve(t + h)
    xm, ym, x1m, y1m, *_ = shape.curve(t - h)
    np.testing.assert_allclose(x1, (xp - xm) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(y1, (yp - ym) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(x2, (x1p - x1m) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(y2, (y1p - y1m) / (2 * h), atol=1e-7)
    # Points of the curve, their curvature, and the definition of the perturbation.
    np.testing.assert_allclose(shape.closest_curvature(x, y), shape.curvature(t), rtol=1e-8)
    a, b = 2.0, 1.0
    rho = a * b / np.sqrt((b * np.cos(t)) ** 2 + (a * np.sin(t)) ** 2)
    ex, ey = rho * np.cos(t), rho * np.sin(t)
    nrm = np.hypot(ex / a**2, ey / b**2)
    disp = 0.1 * np.sin(6 * t)
    np.testing.assert_allclose(x - 0.3, ex + disp * ex / a**2 / nrm, atol=1e-14)
    np.testing.assert_allclose(y, ey + disp * ey / b**2 / nrm, atol=1e-14)
    # Zero amplitude: the ellipse itself, whose curvature has the -1/R sign.
    flat = PerturbedEllipse((2.0, 1.0), (0.0, 0.0), 0.0, 6)
    np.testing.assert_allclose(flat.curvature([0.0, np.pi / 2]), [-2.0, -0.25], rtol=1e-12)
    px, py = random_points(flat, 300)
    np.testing.assert_allclose(flat.signed_distance(px, py),
                               Ellipse((2.0, 1.0)).signed_distance(px, py), atol=1e-10)


def test_polar_exact_area_and_shape():
    modes = [[2, 0.1, 0.0], [4, 0.05, -0.03]]
    p = Polar(1.2, (0.0, 0.0), modes)
    assert p.area() == pytest.approx(np.pi * 1.44 + 0.5 * np.pi * (0.01 + 0.0025 + 0.0009))
    t = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    assert 0.5 * np.mean(p._r(t)[0] ** 2) * 2 * np.pi == pytest.approx(p.area(), rel=1e-13)
    x, y, *_ = p.curve(np.array([0.0]))
    assert x[0] == pytest.approx(1.2 + 0.1 + 0.05) and y[0] == pytest.approx(0.0)
    # Curvature of a polar curve: k = (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^(3/2), kappa = -k.
    th = np.linspace(0, 2 * np.pi, 13)
    r = 1.2 + 0.1 * np.cos(2 * th) + 0.05 * np.cos(4 * th) - 0.03 * np.sin(4 * th)
    r1 = -0.2 * np.sin(2 * th) - 0.2 * np.sin(4 * th) - 0.12 * np.cos(4 * th)
    r2 = -0.4 * np.cos(2 * th) - 0.8 * np.cos(4 * th) + 0.48 * np.sin(4 * th)
    k = (r**2 + 2 * r1**2 - r * r2) / (r**2 + r1**2) ** 1.5
    np.testing.assert_allclose(p.curvature(th), -k, rtol=1e-13)
    with pytest.raises(ValueError):
        Polar(1.0, (0, 0), [[3, 1.5, 0.0]])


# -- union of circles ---------------------------------------------------------------

def test_circles_union():
    u = Circles([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]], [1.0, 1.0, 0.5])
    x = np.array([-2.0, 0.0, 0.5, 5.0, 3.0, 1.5])
    y = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(u.signed_distance(x, y), [-1.0, 1.0, 0.5, 0.5, -1.0, 0.5])
    # Inside, near the cusps at (0.5, +-sqrt(3)/2), the max formula is only a lower bound.
    assert u.signed_distance(0.5, 0.0) < np.sqrt(3) / 2
    np.testing.assert_allclose(u.closest_curvature(x, y), [-1, -1, -1, -2, -1, -1])
    lens = 2 * (np.pi / 3 - np.sqrt(3) / 4)  # overlap of two unit discs one apart
    assert u.area() == pytest.approx(2 * np.pi - lens + 0.25 * np.pi, rel=1e-13)
    assert u.perimeter() == pytest.approx(2 * (2 * np.pi - 2 * np.pi / 3) + np.pi, rel=1e-13)
    assert u.bounding_box() == pytest.approx((-1.0, 5.5, -1.0, 1.0))
    # Outside the union the max formula is the exact distance.
    px, py = RNG.uniform(-2, 7, 400), RNG.uniform(-2, 2, 400)
    out = u.signed_distance(px, py) < 0
    dist = np.min([np.hypot(px - cx, py - cy) - r for (cx, cy), r in
                   zip(u.centers, u.radii)], axis=0)
    np.testing.assert_allclose(-u.signed_distance(px, py)[out], dist[out])
    # A swallowed disc and a duplicate change nothing.
    same = Circles([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0], [0.1, 0.0], [5.0, 0.0]],
                   [1.0, 1.0, 0.5, 0.3, 0.5])
    assert same.area() == pytest.approx(u.area()) and same.perimeter() == pytest.approx(
        u.perimeter())
    with pytest.raises(ValueError, match="phase-field"):
        u.polygon(100)


def test_circles_area_with_a_hole():
    # Six discs on a ring enclose a hole; Green's theorem over the arcs must subtract it.
    ang = np.arange(6) * np.pi / 3
    u = Circles(np.column_stack([2 * np.cos(ang), 2 * np.sin(ang)]), np.full(6, 1.2))
    xs = np.linspace(-3.3, 3.3, 1201)
    X, Y = np.meshgrid(xs, xs)
    grid_area = (u.signed_distance(X, Y) > 0).mean() * 6.6**2
    assert u.signed_distance(0.0, 0.0) < 0
    assert u.area() == pytest.approx(grid_area, rel=2e-3)


# -- factory ----------------------------------------------------------------------

def test_make_shape():
    assert isinstance(make_shape({"shape": "circle", "radius": 1.5}), Circle)
    e = make_shape({"shape": "ellipse", "semi_axes": [2, 1], "center": [1, 0]})
    assert isinstance(e, Ellipse) and e.signed_distance(1.0, 0.0) == pytest.approx(1.0)
    assert isinstance(make_shape({"shape": "circles", "centers": [[0, 0]], "radii": [1]}),
                      Circles)
    p = make_shape({"shape": "polar", "radius": 1, "center": [0, 0], "modes": [[3, 0.1, 0]]})
    assert isinstance(p, Polar)
    pe = make_shape({"shape": "perturbed-ellipse", "semi_axes": [2, 1], "amplitude": 0.1,
                     "mode": 4})
    assert isinstance(pe, PerturbedEllipse) and tuple(pe.center) == (0.0, 0.0)
    with pytest.raises(ValueError, match="unknown initial shape"):
        make_shape({"shape": "square"})
