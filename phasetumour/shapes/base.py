"""What every initial shape answers (:class:`Shape`), and the generic point queries of a
shape bounded by one parametrised curve (:class:`ParametricShape`)."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from scipy.spatial import cKDTree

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
