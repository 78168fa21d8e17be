"""The ellipse, with an exact signed distance, and the circle as its special case."""

from __future__ import annotations

import numpy as np
from scipy.special import ellipe

from .base import _TWO_PI, ParametricShape, _center, _points


class Ellipse(ParametricShape):
    r"""Axis-aligned ellipse :math:`((x-c_x)/a)^2 + ((y-c_y)/b)^2 \le 1`.

    The signed distance is exact: the foot point is the root of Eberly's monotone
    one-dimensional equation (D. Eberly, "Distance from a point to an ellipse, an
    ellipsoid, or a hyperellipsoid"), solved by Newton steps from the left (monotone for
    this convex decreasing function) interleaved with geometric bisection, so it
    converges for every point, including the centre and the axes. The curve
    parameter of :meth:`curve` is the eccentric angle.

    Parameters
    ----------
    semi_axes : (float, float)
        ``(a, b)``: semi-axis along x, semi-axis along y.
    center : (float, float), optional
    """

    def __init__(self, semi_axes, center=(0.0, 0.0)):
        a, b = (float(v) for v in semi_axes)
        if not (a > 0 and b > 0):
            raise ValueError(f"semi_axes must be positive, got {semi_axes!r}")
        self.semi_axes = (a, b)
        self.center = _center(center)

    def __repr__(self):
        return f"Ellipse(semi_axes={self.semi_axes}, center={tuple(self.center)})"

    def curve(self, t):
        t = np.asarray(t, dtype=float)
        c, s = np.cos(t), np.sin(t)
        a, b = self.semi_axes
        return (self.center[0] + a * c, self.center[1] + b * s,
                -a * s, b * c, -a * c, -b * s)

    def distance_and_curvature(self, x, y):
        x, y = _points(x, y)
        a, b = self.semi_axes
        u, v = np.abs(x - self.center[0]), np.abs(y - self.center[1])
        if a == b:
            d = a - np.hypot(u, v)
            return d, np.full(d.shape, -1.0 / a)
        # Work in the frame where the first semi-axis is the major one.
        (e0, e1), (y0, y1) = ((a, b), (u, v)) if a > b else ((b, a), (v, u))
        theta = _ellipse_foot_angle(e0, e1, y0.ravel(), y1.ravel()).reshape(u.shape)
        c, s = np.cos(theta), np.sin(theta)
        dist = np.hypot(e0 * c - y0, e1 * s - y1)
        inside = (y0 / e0) ** 2 + (y1 / e1) ** 2 < 1.0
        kappa = -e0 * e1 / (e0**2 * s**2 + e1**2 * c**2) ** 1.5
        return np.where(inside, dist, -dist), kappa

    def area(self):
        a, b = self.semi_axes
        return np.pi * a * b

    def perimeter(self):
        big, small = max(self.semi_axes), min(self.semi_axes)
        return 4.0 * big * float(ellipe(1.0 - (small / big) ** 2))

    def bounding_box(self):
        (cx, cy), (a, b) = self.center, self.semi_axes
        return (cx - a, cx + a, cy - b, cy + b)


class Circle(Ellipse):
    """Disc of radius `radius` about `center`: the ellipse of equal semi-axes, with its
    distance and curvature in closed form."""

    def __init__(self, radius: float, center=(0.0, 0.0)):
        if not radius > 0:
            raise ValueError(f"radius must be positive, got {radius}")
        super().__init__((radius, radius), center)
        self.radius = float(radius)

    def __repr__(self):
        return f"Circle(radius={self.radius}, center={tuple(self.center)})"

    def signed_distance(self, x, y):
        x, y = _points(x, y)
        return self.radius - np.hypot(x - self.center[0], y - self.center[1])

    def closest_curvature(self, x, y):
        x, _ = _points(x, y)
        return np.full(x.shape, -1.0 / self.radius)

    def distance_and_curvature(self, x, y):
        return self.signed_distance(x, y), self.closest_curvature(x, y)

    def perimeter(self):
        return _TWO_PI * self.radius


def _ellipse_foot_angle(e0, e1, y0, y1):
    r"""Eccentric angle of the closest point of :math:`(x/e_0)^2 + (y/e_1)^2 = 1`,
    :math:`e_0 > e_1`, to points :math:`(y_0, y_1)` of the closed first quadrant.

    Off the major axis (:math:`y_1 > 0`) the foot is
    :math:`x = (r_0 y_0/(\sigma + r_0 - 1), y_1/\sigma)` with :math:`r_0 = (e_0/e_1)^2` and
    :math:`\sigma` the unique root of

    .. math::

        F(\sigma) = \left(\frac{r_0 z_0}{\sigma + r_0 - 1}\right)^2
                  + \left(\frac{z_1}{\sigma}\right)^2 - 1, \qquad z_i = y_i / e_i,

    on :math:`[z_1, \max(1, |(r_0 z_0, z_1)|)]`. (This is Eberly's :math:`s` shifted,
    :math:`\sigma = s + 1`, so that the root keeps full relative precision when
    :math:`y_1 \to 0`.) The returned angle re-projects the foot onto the ellipse, so the
    distance error is second order in any residual root error.
    """
    theta = np.zeros_like(y0)
    r0 = (e0 / e1) ** 2
    r0m1 = (e0 - e1) * (e0 + e1) / e1**2  # r0 - 1 without cancellation

    off = y1 > 1e-100 * e1  # below this the on-axis answer is exact to 1e-100 (Lipschitz)
    n0, z1 = r0 * y0[off] / e0, y1[off] / e1

    def F(sig, n0, z1):
        p, q = n0 / (sig + r0m1), z1 / sig
        return p * p + q * q - 1.0, -2.0 * (p * p / (sig + r0m1) + q * q / sig)

    lo = z1.copy()                                               # F(lo) >= 0
    inside = (n0 / r0) ** 2 + z1 * z1 < 1.0
    hi = np.where(inside, 1.0, np.maximum(np.hypot(n0, z1), lo))  # F(hi) <= 0
    active = np.arange(lo.size)
    for _ in range(200):
        na, za, la, ha = n0[active], z1[active], lo[active], hi[active]
        f, df = F(la, na, za)
        # F is convex and decreasing, so a Newton step from the left never overshoots.
        step = np.where(df < 0, -f / df, 0.0)
        cand = np.clip(la + step, la, ha)
        left = F(cand, na, za)[0] >= 0
        la, ha = np.where(left, cand, la), np.where(left, ha, cand)
        # Geometric bisection: the root can sit many decades below the upper bound.
        mid = np.sqrt(la * ha)
        left = F(mid, na, za)[0] >= 0
        la, ha = np.where(left, mid, la), np.where(left, ha, mid)
        lo[active], hi[active] = la, ha
        active = active[(step > 2e-15 * la) & (ha - la > 2e-15 * ha)]
        if active.size == 0:
            break
    theta[off] = np.arctan2(z1 / lo, n0 / (lo + r0m1))

    # On the major axis: inside near the centre the foot leaves the axis (two
    # symmetric feet, take the upper one); otherwise it is the vertex (theta = 0).
    on = ~off
    xde0 = e0 * y0[on] / ((e0 - e1) * (e0 + e1))
    theta[on] = np.where(xde0 < 1.0, np.arccos(np.minimum(xde0, 1.0)), 0.0)
    return theta
