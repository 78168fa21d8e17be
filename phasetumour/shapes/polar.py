"""Perturbed shapes: a star-shaped curve in polar form and an ellipse displaced along its
normal (the paper's non-symmetric initial tumour)."""

from __future__ import annotations

import numpy as np

from .base import _TWO_PI, ParametricShape, _center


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
