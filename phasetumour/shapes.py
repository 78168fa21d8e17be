r"""Initial shapes :math:`\Gamma(0)`: signed distance, closest-point curvature, polygons.

Conventions (DESIGN.md §1): the signed distance :math:`d` is **positive inside**, and the
curvature is :math:`\kappa = -1/R` on a circle of radius :math:`R`, i.e. negative where
the curve is convex as seen from inside. For a counter-clockwise parametrisation
:math:`X(t)`

.. math::

    \kappa = -\frac{x' y'' - y' x''}{|X'|^3}.

All point queries are vectorised: ``x`` and ``y`` may be arrays of any (broadcastable)
shape and the result has the broadcast shape.

This module is a leaf (numpy and scipy only) so the front-tracking solver can use it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import ellipe

__all__ = [
    "Shape",
    "ParametricShape",
    "Circle",
    "Ellipse",
    "Circles",
    "Polar",
    "PerturbedEllipse",
    "make_shape",
]

_TWO_PI = 2.0 * np.pi


def _points(x, y):
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return x, y


def _center(center) -> np.ndarray:
    c = np.asarray(center, dtype=float).reshape(-1)
    if c.shape != (2,):
        raise ValueError(f"center must have two coordinates, got {center!r}")
    return c


class Shape(ABC):
    """An initial tissue shape :math:`\\Omega(0)` with boundary :math:`\\Gamma(0)`."""

    @abstractmethod
    def signed_distance(self, x, y) -> np.ndarray:
        """Signed distance to :math:`\\Gamma(0)`, positive inside."""

    @abstractmethod
    def closest_curvature(self, x, y) -> np.ndarray:
        """Curvature of :math:`\\Gamma(0)` at the point of :math:`\\Gamma(0)` closest to (x, y)."""

    def distance_and_curvature(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Both :meth:`signed_distance` and :meth:`closest_curvature` (one foot-point search
        where the subclass can share it)."""
        return self.signed_distance(x, y), self.closest_curvature(x, y)

    @abstractmethod
    def polygon(self, n: int) -> np.ndarray:
        """``(n, 2)`` counter-clockwise vertices along :math:`\\Gamma(0)`."""

    @abstractmethod
    def area(self) -> float:
        """Area of :math:`\\Omega(0)`."""

    @abstractmethod
    def perimeter(self) -> float:
        """Length of :math:`\\Gamma(0)`."""

    @abstractmethod
    def bounding_box(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of :math:`\\Omega(0)`."""


class ParametricShape(Shape):
    r"""A shape bounded by one smooth closed curve :math:`X(t)`, :math:`t \in [0, 2\pi)`,
    traversed counter-clockwise.

    Subclasses implement :meth:`curve`. The generic point queries use a dense sampling
    of ``n_samples`` points: the nearest sample (``cKDTree``) seeds a few safeguarded
    Newton steps on :math:`t` for the foot point, and the sign comes from the side of the
    outward normal at the foot, which is exact at a converged foot point and costs O(1)
    per point (a point-in-polygon test costs O(n_samples) per point).
    """

    n_samples = 4096
    _newton_steps = 8

    @abstractmethod
    def curve(self, t) -> tuple[np.ndarray, ...]:
        r"""Point and derivatives of the curve: ``(x, y, x', y', x'', y'')`` at `t`."""

    # -- dense sampling, built once -------------------------------------------------
    def _dense(self):
        if getattr(self, "_dense_cache", None) is None:
            t = np.linspace(0.0, _TWO_PI, self.n_samples, endpoint=False)
            x, y, x1, y1, *_ = self.curve(t)
            xy = np.column_stack([x, y])
            # Large leaves: the queries come from whole grids, many far from the curve,
            # where a deep tree spends its time descending.
            self._dense_cache = (t, xy, np.hypot(x1, y1), cKDTree(xy, leafsize=64))
        return self._dense_cache

    def _check_orientation(self):
        if self.area() <= 0:
            raise ValueError(f"{type(self).__name__}: the curve is not counter-clockwise "
                             "(non-positive enclosed area); check its parameters")

    # -- foot point -------------------------------------------------------------------
    def foot_parameter(self, x, y) -> np.ndarray:
        """Curve parameter :math:`t` of the point of the curve closest to (x, y)."""
        x, y = _points(x, y)
        t_s, xy, _, tree = self._dense()
        px, py = x.ravel(), y.ravel()
        _, idx = tree.query(np.column_stack([px, py]))
        t = t_s[idx]
        h = _TWO_PI / self.n_samples
        dist2 = (xy[idx, 0] - px) ** 2 + (xy[idx, 1] - py) ** 2
        active = np.arange(t.size)
        for _ in range(self._newton_steps):
            ta, pxa, pya = t[active], px[active], py[active]
            cx, cy, cx1, cy1, cx2, cy2 = self.curve(ta)
            ex, ey = cx - pxa, cy - pya
            g1 = ex * cx1 + ey * cy1  # (1/2) d|X - p|^2/dt
            speed2 = cx1 * cx1 + cy1 * cy1
            g2 = speed2 + ex * cx2 + ey * cy2
            # Near an evolute g2 <= 0 and a Newton step would climb: fall back to a
            # damped gradient step there, and never move further than one sample spacing.
            step = np.clip(-g1 / np.maximum(g2, 0.1 * speed2), -h, h)
            nx, ny, *_ = self.curve(ta + step)
            new2 = (nx - pxa) ** 2 + (ny - pya) ** 2
            better = new2 <= dist2[active]
            t[active[better]] = ta[better] + step[better]
            dist2[active[better]] = new2[better]
            # A rejected step would be rejected again: only improving points go on.
            active = active[better & (np.abs(step) > 1e-13)]
            if active.size == 0:
                break
        return np.mod(t, _TWO_PI).reshape(x.shape)

    def distance_and_curvature(self, x, y):
        x, y = _points(x, y)
        t = self.foot_parameter(x, y)
        cx, cy, cx1, cy1, cx2, cy2 = self.curve(t)
        dist = np.hypot(x - cx, y - cy)
        # Outward normal of a CCW curve is (y', -x')/|X'|: inside means (p - X).n < 0.
        inside = (x - cx) * cy1 - (y - cy) * cx1 < 0
        speed = np.hypot(cx1, cy1)
        kappa = -(cx1 * cy2 - cy1 * cx2) / speed**3
        return np.where(inside, dist, -dist), kappa

    def signed_distance(self, x, y):
        return self.distance_and_curvature(x, y)[0]

    def closest_curvature(self, x, y):
        return self.distance_and_curvature(x, y)[1]

    def curvature(self, t) -> np.ndarray:
        r"""Curvature :math:`\kappa(t)` of the curve (:math:`-1/R` on a circle)."""
        _, _, x1, y1, x2, y2 = self.curve(np.asarray(t, dtype=float))
        return -(x1 * y2 - y1 * x2) / np.hypot(x1, y1) ** 3

    # -- global quantities ---------------------------------------------------------
    def polygon(self, n: int) -> np.ndarray:
        """``(n, 2)`` counter-clockwise vertices at equal arc-length spacing, starting at
        :math:`t = 0`."""
        n = int(n)
        if n < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, got {n}")
        t_s, _, speed, _ = self._dense()
        # Cumulative arc length by the trapezoid rule, with the closing interval.
        h = _TWO_PI / self.n_samples
        s = np.concatenate([[0.0], np.cumsum(0.5 * h * (speed + np.roll(speed, -1)))])
        t_knots = np.append(t_s, _TWO_PI)
        t = np.interp(np.linspace(0.0, s[-1], n, endpoint=False), s, t_knots)
        x, y, *_ = self.curve(t)
        return np.column_stack([x, y])

    def area(self) -> float:
        # Trapezoid rule on a smooth periodic integrand: spectrally accurate.
        t, xy, _, _ = self._dense()
        _, _, x1, y1, _, _ = self.curve(t)
        return float(0.5 * np.mean(xy[:, 0] * y1 - xy[:, 1] * x1) * _TWO_PI)

    def perimeter(self) -> float:
        _, _, speed, _ = self._dense()
        return float(np.mean(speed) * _TWO_PI)

    def bounding_box(self):
        _, xy, _, _ = self._dense()
        return (float(xy[:, 0].min()), float(xy[:, 0].max()),
                float(xy[:, 1].min()), float(xy[:, 1].max()))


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


class Circles(Shape):
    r"""Union of discs :math:`\bigcup_k \{|x - c_k| < r_k\}`.

    The signed distance used is :math:`\max_k (r_k - |x - c_k|)`. It is exact outside
    the union; inside it is a lower bound of the true distance, wrong only where the
    closest point of the boundary lies on a disc other than the maximising one, i.e. near
    the cusps where circles meet. Area and perimeter are exact (Green's theorem over the
    uncovered arcs).

    Parameters
    ----------
    centers : array_like, shape (k, 2)
    radii : array_like, shape (k,)
    """

    def __init__(self, centers, radii):
        self.centers = np.asarray(centers, dtype=float).reshape(-1, 2)
        self.radii = np.asarray(radii, dtype=float).reshape(-1)
        if len(self.radii) != len(self.centers) or len(self.radii) == 0:
            raise ValueError("circles: need as many radii as centres, and at least one")
        if np.any(self.radii <= 0):
            raise ValueError("circles: radii must be positive")

    def __repr__(self):
        return f"Circles(centers={self.centers.tolist()}, radii={self.radii.tolist()})"

    def _per_disc(self, x, y):
        x, y = _points(x, y)
        cx = self.centers[:, 0].reshape((-1,) + (1,) * x.ndim)
        cy = self.centers[:, 1].reshape((-1,) + (1,) * x.ndim)
        r = self.radii.reshape((-1,) + (1,) * x.ndim)
        return r - np.hypot(x - cx, y - cy)

    def signed_distance(self, x, y):
        return self._per_disc(x, y).max(axis=0)

    def closest_curvature(self, x, y):
        return -1.0 / self.radii[self._per_disc(x, y).argmax(axis=0)]

    def distance_and_curvature(self, x, y):
        d = self._per_disc(x, y)
        return d.max(axis=0), -1.0 / self.radii[d.argmax(axis=0)]

    def polygon(self, n: int):
        raise ValueError("the polygon solver cannot represent a union of circles; "
                         "use the phase-field solver for shape = 'circles'")

    def _arcs(self):
        """Uncovered arcs ``(k, theta_start, theta_end)`` of the boundary, CCW about c_k."""
        arcs = []
        for i, (ci, ri) in enumerate(zip(self.centers, self.radii)):
            covered = []
            swallowed = False
            for j, (cj, rj) in enumerate(zip(self.centers, self.radii)):
                if j == i:
                    continue
                D = float(np.hypot(*(cj - ci)))
                if D + ri < rj or (D + ri == rj and (D > 0 or j < i)):
                    swallowed = True  # disc i lies inside disc j (ties: keep one copy)
                    break
                if D >= ri + rj or D + rj <= ri:
                    continue  # disjoint, or disc j inside disc i
                phi = np.arctan2(cj[1] - ci[1], cj[0] - ci[0])
                half = np.arccos(np.clip((ri * ri + D * D - rj * rj) / (2 * ri * D), -1, 1))
                lo = np.mod(phi - half, _TWO_PI)
                if lo + 2 * half <= _TWO_PI:
                    covered.append((lo, lo + 2 * half))
                else:
                    covered += [(lo, _TWO_PI), (0.0, lo + 2 * half - _TWO_PI)]
            if swallowed:
                continue
            start = 0.0
            for lo, hi in sorted(covered):
                if lo > start:
                    arcs.append((i, start, lo))
                start = max(start, hi)
            if start < _TWO_PI:
                arcs.append((i, start, _TWO_PI))
        return arcs

    def area(self):
        total = 0.0
        for k, t0, t1 in self._arcs():
            (cx, cy), r = self.centers[k], self.radii[k]
            # (1/2) \int (x dy - y dx) along the arc.
            total += 0.5 * (r * r * (t1 - t0) + r * cx * (np.sin(t1) - np.sin(t0))
                            + r * cy * (np.cos(t0) - np.cos(t1)))
        return float(total)

    def perimeter(self):
        return float(sum(self.radii[k] * (t1 - t0) for k, t0, t1 in self._arcs()))

    def bounding_box(self):
        c, r = self.centers, self.radii
        return (float((c[:, 0] - r).min()), float((c[:, 0] + r).max()),
                float((c[:, 1] - r).min()), float((c[:, 1] + r).max()))


class Polar(ParametricShape):
    r"""Star-shaped curve :math:`r(\theta) = R + \sum_n a_n \cos n\theta + b_n \sin n\theta`
    about `center`.

    Parameters
    ----------
    radius : float
        Mean radius :math:`R`.
    center : (float, float), optional
    modes : array_like, shape (m, 3)
        Rows ``[n, a_n, b_n]``.
    """

    def __init__(self, radius: float, center=(0.0, 0.0), modes=()):
        self.radius = float(radius)
        self.center = _center(center)
        m = np.asarray(modes, dtype=float).reshape(-1, 3)
        self.modes = m
        self._n, self._a, self._b = (m[:, k, None] for k in range(3))
        t = np.linspace(0.0, _TWO_PI, self.n_samples, endpoint=False)
        if not np.all(self._r(t)[0] > 0):
            raise ValueError("polar: r(theta) must stay positive for a simple curve")

    def __repr__(self):
        return (f"Polar(radius={self.radius}, center={tuple(self.center)}, "
                f"modes={self.modes.tolist()})")

    def _r(self, t):
        """r, r', r'' at angles t (any shape)."""
        t = np.asarray(t, dtype=float)
        nt = self._n * t.reshape(-1)
        c, s = np.cos(nt), np.sin(nt)
        n, a, b = self._n, self._a, self._b
        r = self.radius + (a * c + b * s).sum(axis=0)
        r1 = (n * (b * c - a * s)).sum(axis=0)
        r2 = (-n * n * (a * c + b * s)).sum(axis=0)
        return r.reshape(t.shape), r1.reshape(t.shape), r2.reshape(t.shape)

    def curve(self, t):
        t = np.asarray(t, dtype=float)
        r, r1, r2 = self._r(t)
        c, s = np.cos(t), np.sin(t)
        # X = r e_r, X' = r' e_r + r e_t, X'' = (r'' - r) e_r + 2 r' e_t.
        ar, at = r2 - r, 2.0 * r1
        return (self.center[0] + r * c, self.center[1] + r * s,
                r1 * c - r * s, r1 * s + r * c,
                ar * c - at * s, ar * s + at * c)

    def area(self):
        # (1/2) \int r^2 dtheta, with Parseval; a mode n = 0 just shifts the radius.
        n, a, b = self.modes.T
        R = self.radius + a[n == 0].sum()
        return float(np.pi * R**2 + 0.5 * np.pi * (a[n != 0] ** 2 + b[n != 0] ** 2).sum())


class PerturbedEllipse(ParametricShape):
    r"""Ellipse whose point at polar angle :math:`\theta` is moved along the ellipse's
    outward unit normal by :math:`A \sin(m\theta)`.

    With :math:`\rho(\theta) = ab/\sqrt{b^2\cos^2\theta + a^2\sin^2\theta}` the ellipse
    point and :math:`n = (\cos\psi, \sin\psi)`, :math:`\tan\psi = (a^2/b^2)\tan\theta`,
    its normal,

    .. math::

        X(\theta) = c + \rho(\theta)(\cos\theta, \sin\theta) + A\sin(m\theta)\, n(\theta).

    The curve parameter is the polar angle :math:`\theta`.

    Parameters
    ----------
    semi_axes : (float, float)
        ``(a, b)`` along x and y.
    center : (float, float), optional
    amplitude : float
        :math:`A`.
    mode : int
        :math:`m`.
    """

    def __init__(self, semi_axes, center=(0.0, 0.0), amplitude=0.0, mode=0):
        a, b = (float(v) for v in semi_axes)
        if not (a > 0 and b > 0):
            raise ValueError(f"semi_axes must be positive, got {semi_axes!r}")
        self.semi_axes = (a, b)
        self.center = _center(center)
        self.amplitude = float(amplitude)
        self.mode = int(mode)
        self._check_orientation()

    def __repr__(self):
        return (f"PerturbedEllipse(semi_axes={self.semi_axes}, center={tuple(self.center)}, "
                f"amplitude={self.amplitude}, mode={self.mode})")

    def curve(self, t):
        t = np.asarray(t, dtype=float)
        a, b = self.semi_axes
        A, m = self.amplitude, self.mode
        c, s = np.cos(t), np.sin(t)
        c2, s2 = np.cos(2 * t), np.sin(2 * t)
        # Ellipse radius rho = ab D^(-1/2), D = b^2 cos^2 + a^2 sin^2.
        D = b * b * c * c + a * a * s * s
        D1, D2 = (a * a - b * b) * s2, 2.0 * (a * a - b * b) * c2
        rho = a * b / np.sqrt(D)
        rho1 = -0.5 * rho * D1 / D
        rho2 = rho * (0.75 * (D1 / D) ** 2 - 0.5 * D2 / D)
        # Normal angle psi = atan2(a^2 sin, b^2 cos): psi' = a^2 b^2 / G.
        G = b**4 * c * c + a**4 * s * s
        psi = np.arctan2(a * a * s, b * b * c)
        psi1 = a * a * b * b / G
        psi2 = -psi1 * (a**4 - b**4) * s2 / G
        nx, ny = np.cos(psi), np.sin(psi)   # normal n; its left turn is (-ny, nx)
        h = A * np.sin(m * t)
        h1, h2 = A * m * np.cos(m * t), -A * m * m * np.sin(m * t)
        # X = rho e_r + h n, with e_r' = e_t, e_t' = -e_r, n' = psi' n_perp, n_perp' = -psi' n.
        er, et = (c, s), (-s, c)
        nn, npp = (nx, ny), (-ny, nx)
        k0 = (rho, 0.0 * t, h, 0.0 * t)
        k1 = (rho1, rho, h1, h * psi1)
        k2 = (rho2 - rho, 2.0 * rho1, h2 - h * psi1**2, 2.0 * h1 * psi1 + h * psi2)
        out = []
        for (ce_r, ce_t, cn, cp) in (k0, k1, k2):
            out.append([ce_r * er[i] + ce_t * et[i] + cn * nn[i] + cp * npp[i] for i in (0, 1)])
        (x, y), (x1, y1), (x2, y2) = out
        return self.center[0] + x, self.center[1] + y, x1, y1, x2, y2


def make_shape(initial: dict) -> Shape:
    """Build the initial shape from a scenario's ``[initial]`` table.

    Parameters
    ----------
    initial : dict
        ``{"shape": name, ...}`` with name one of ``"circle"`` (radius, center),
        ``"ellipse"`` (semi_axes, center), ``"circles"`` (centers, radii), ``"polar"``
        (radius, center, modes) or ``"perturbed-ellipse"`` (semi_axes, center,
        amplitude, mode). ``center`` defaults to (0, 0). The table is assumed validated.

    Returns
    -------
    Shape

    Raises
    ------
    ValueError
        For an unknown shape name.
    """
    name = initial.get("shape")
    center = initial.get("center", (0.0, 0.0))
    if name == "circle":
        return Circle(initial["radius"], center)
    if name == "ellipse":
        return Ellipse(initial["semi_axes"], center)
    if name == "circles":
        return Circles(initial["centers"], initial["radii"])
    if name == "polar":
        return Polar(initial["radius"], center, initial.get("modes", ()))
    if name == "perturbed-ellipse":
        return PerturbedEllipse(initial["semi_axes"], center, initial["amplitude"],
                                initial["mode"])
    raise ValueError(f"unknown initial shape {name!r}; expected one of 'circle', "
                     "'ellipse', 'circles', 'polar', 'perturbed-ellipse'")
