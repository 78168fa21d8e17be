"""A union of discs: the merging demo's two tumours."""

from __future__ import annotations

import numpy as np

from .base import _TWO_PI, Shape, _points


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
