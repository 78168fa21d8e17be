r"""Initial shapes in three dimensions: the sphere, the axis-aligned ellipsoid and a
union of spheres.

The conventions are those of the plane (docs/design.md §1.2, §2.6): the signed distance
is positive inside, and :math:`\kappa` is the **sum** of the principal curvatures,
negative where the surface is convex seen from inside: :math:`\kappa = -2/R` on a sphere.
Point queries take ``x, y, z`` arrays of any broadcastable shape.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ellipeinc, ellipkinc

__all__ = ["Solid", "Sphere", "Ellipsoid", "Spheres"]


def _points(x, y, z):
    return np.broadcast_arrays(*(np.asarray(c, dtype=float) for c in (x, y, z)))


def _center(center) -> np.ndarray:
    c = np.asarray(center, dtype=float).reshape(-1)
    if c.shape != (3,):
        raise ValueError(f"center must have three coordinates, got {center!r}")
    return c


class Solid:
    """An initial tissue :math:`\\Omega(0) \\subset \\mathbb{R}^3` with boundary
    :math:`\\Gamma(0)`: what the 3D phase-field stepper asks of it."""

    dim = 3

    def signed_distance(self, x, y, z):
        """Signed distance to :math:`\\Gamma(0)`, positive inside."""
        return self.distance_and_curvature(x, y, z)[0]

    def closest_curvature(self, x, y, z):
        """:math:`\\kappa_1 + \\kappa_2` of :math:`\\Gamma(0)` at its point closest to
        (x, y, z)."""
        return self.distance_and_curvature(x, y, z)[1]

    def distance_and_curvature(self, x, y, z):
        raise NotImplementedError

    def polygon(self, n):
        raise ValueError("a 3D shape has no polygon: the parametric solver runs in 2D")


class Ellipsoid(Solid):
    r"""The axis-aligned ellipsoid :math:`\sum_i ((x_i - c_i)/a_i)^2 \le 1`.

    The foot point is exact, the root of Eberly's monotone equation ("Distance from a
    point to an ellipse, an ellipsoid, or a hyperellipsoid"): with the point folded into
    the positive octant, :math:`y_i \ge 0`, and :math:`a_{\min}` the smallest semi-axis,
    the foot is :math:`x_i = a_i^2 y_i/(s + a_i^2 - a_{\min}^2)` for the one
    :math:`s > 0` with

    .. math::
        F(s) = \sum_i \Big(\frac{a_i y_i}{s + a_i^2 - a_{\min}^2}\Big)^2 - 1 = 0,

    decreasing in :math:`s`, bracketed by :math:`a_{\min} y_{\min} \le s \le |(a_i y_i)|`.
    Geometric bisection finds it for every point: the root spans many decades near the
    medial surface, where :math:`y_{\min} \to 0` (there :math:`y_{\min}` is raised to
    :math:`10^{-12} a_{\min}`, which moves the distance by far less than round-off
    elsewhere). At the foot,

    .. math::
        \kappa = \frac{|x|^2 - a_0^2 - a_1^2 - a_2^2}
                      {(a_0 a_1 a_2)^2\,\big(\sum_i x_i^2/a_i^4\big)^{3/2}},

    twice the mean curvature, :math:`-2/R` when all :math:`a_i = R`.

    Parameters
    ----------
    semi_axes : (float, float, float)
    center : (float, float, float), optional
    """

    _bisections = 110  # halves log(s1/s0) < 2**7 to below 1e-16

    def __init__(self, semi_axes, center=(0.0, 0.0, 0.0)):
        a = np.asarray(semi_axes, dtype=float).reshape(-1)
        if a.shape != (3,) or not np.all(a > 0):
            raise ValueError(f"semi_axes must be three positive numbers, got {semi_axes!r}")
        self.semi_axes = tuple(float(v) for v in a)
        self.center = _center(center)

    def __repr__(self):
        return f"{type(self).__name__}(semi_axes={self.semi_axes}, center={tuple(self.center)})"

    def distance_and_curvature(self, x, y, z):
        pts = _points(x, y, z)
        shape = pts[0].shape
        a = np.asarray(self.semi_axes)
        p = np.stack([np.abs(c.ravel() - self.center[k]) for k, c in enumerate(pts)])
        if np.all(a == a[0]):
            d = a[0] - np.sqrt(np.sum(p * p, axis=0))
            return d.reshape(shape), np.full(shape, -2.0 / a[0])
        smallest = int(np.argmin(a))
        p[smallest] = np.maximum(p[smallest], 1e-12 * a[smallest])
        shift = (a * a - a[smallest] ** 2)[:, None]
        ay = a[:, None] * p
        lo, hi = ay[smallest].copy(), np.sqrt(np.sum(ay * ay, axis=0))
        for _ in range(self._bisections):
            mid = np.sqrt(lo * hi)
            positive = np.sum((ay / (mid + shift)) ** 2, axis=0) > 1.0
            lo = np.where(positive, mid, lo)
            hi = np.where(positive, hi, mid)
        s = np.sqrt(lo * hi)
        foot = (a * a)[:, None] * p / (s + shift)
        dist = np.sqrt(np.sum((foot - p) ** 2, axis=0))
        inside = np.sum((p / a[:, None]) ** 2, axis=0) < 1.0
        kappa = ((np.sum(foot * foot, axis=0) - np.sum(a * a))
                 / (np.prod(a) ** 2 * np.sum(foot * foot / (a ** 4)[:, None], axis=0) ** 1.5))
        return np.where(inside, dist, -dist).reshape(shape), kappa.reshape(shape)

    def volume(self):
        """:math:`\\frac43\\pi a_0 a_1 a_2`."""
        return 4.0 / 3.0 * np.pi * float(np.prod(self.semi_axes))

    def surface_area(self):
        r"""Legendre's formula with incomplete elliptic integrals, for
        :math:`a \ge b \ge c`, :math:`\cos\phi = c/a`,
        :math:`k^2 = a^2(b^2 - c^2)/(b^2(a^2 - c^2))`:
        :math:`2\pi c^2 + \frac{2\pi ab}{\sin\phi}(E(\phi, k)\sin^2\phi + F(\phi, k)\cos^2\phi)`."""
        a, b, c = sorted(self.semi_axes, reverse=True)
        if a == c:
            return 4.0 * np.pi * a * a
        phi = np.arccos(c / a)
        m = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
        s = np.sin(phi)
        return float(2 * np.pi * c * c + 2 * np.pi * a * b / s
                     * (ellipeinc(phi, m) * s * s + ellipkinc(phi, m) * np.cos(phi) ** 2))

    def bounding_box(self):
        """``(xmin, xmax, ymin, ymax, zmin, zmax)``."""
        return tuple(float(v) for c, r in zip(self.center, self.semi_axes)
                     for v in (c - r, c + r))


class Sphere(Ellipsoid):
    """The ball of radius ``radius`` about ``center``."""

    def __init__(self, radius, center=(0.0, 0.0, 0.0)):
        super().__init__((radius,) * 3, center)
        self.radius = float(radius)

    def __repr__(self):
        return f"Sphere(radius={self.radius}, center={tuple(self.center)})"


class Spheres(Solid):
    r"""Union of balls :math:`\bigcup_k \{|x - c_k| < r_k\}`, with the signed distance
    :math:`\max_k (r_k - |x - c_k|)`: exact outside the union, a lower bound inside,
    wrong only near the circles where two spheres meet (as :class:`~.circles.Circles`).

    Parameters
    ----------
    centers : array_like, shape (k, 3)
    radii : array_like, shape (k,)
    """

    def __init__(self, centers, radii):
        self.centers = np.asarray(centers, dtype=float).reshape(-1, 3)
        self.radii = np.asarray(radii, dtype=float).reshape(-1)
        if len(self.radii) != len(self.centers) or len(self.radii) == 0:
            raise ValueError("spheres: need as many radii as centres, and at least one")
        if np.any(self.radii <= 0):
            raise ValueError("spheres: radii must be positive")

    def __repr__(self):
        return f"Spheres(centers={self.centers.tolist()}, radii={self.radii.tolist()})"

    def distance_and_curvature(self, x, y, z):
        pts = _points(x, y, z)
        extra = (1,) * pts[0].ndim
        r2 = sum((c - self.centers[:, k].reshape((-1,) + extra)) ** 2
                 for k, c in enumerate(pts))
        d = self.radii.reshape((-1,) + extra) - np.sqrt(r2)
        return d.max(axis=0), -2.0 / self.radii[d.argmax(axis=0)]

    def bounding_box(self):
        c, r = self.centers, self.radii
        return tuple(float(v) for k in range(3)
                     for v in ((c[:, k] - r).min(), (c[:, k] + r).max()))
