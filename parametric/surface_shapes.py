r"""Closed triangulated surfaces to start from: the geodesic sphere and the ellipsoid
(docs/design.md §6.9), outward-oriented as :mod:`parametric.surface` expects.
"""

from __future__ import annotations

import numpy as np

from .surface import edges

__all__ = ["icosphere", "ellipsoid"]


def _subdivide(X, F):
    """Split every triangle into four at its edge midpoints, projected to the unit
    sphere."""
    E = edges(F)
    n = len(X)
    mid = X[E[:, 0]] + X[E[:, 1]]
    X = np.vstack((X, mid / np.linalg.norm(mid, axis=1)[:, None]))
    key = E[:, 0].astype(np.int64) * n + E[:, 1]
    order = np.argsort(key)

    def m(i, j):
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        return n + order[np.searchsorted(key[order], lo.astype(np.int64) * n + hi)]

    a, b, c = F[:, 0], F[:, 1], F[:, 2]
    ab, bc, ca = m(a, b), m(b, c), m(c, a)
    F = np.concatenate((np.stack((a, ab, ca), 1), np.stack((ab, b, bc), 1),
                        np.stack((ca, bc, c), 1), np.stack((ab, bc, ca), 1)))
    return X, F


def icosphere(level: int, radius: float = 1.0, center=(0.0, 0.0, 0.0)):
    """Geodesic sphere: the icosahedron, each triangle split into four ``level`` times,
    vertices on the sphere. ``10 * 4**level + 2`` vertices, edge length about
    ``1.1 * radius / 2**level``.

    Returns
    -------
    X : (N, 3) ndarray
    F : (M, 3) ndarray of int
    """
    t = (1.0 + np.sqrt(5.0)) / 2.0
    X = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                 dtype=float)
    X /= np.linalg.norm(X, axis=1)[:, None]
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    for _ in range(int(level)):
        X, F = _subdivide(X, F)
    return radius * X + np.asarray(center, dtype=float), F


def ellipsoid(level: int, axes=(1.0, 0.5, 1.0), relax: int | None = None):
    r"""The ellipsoid :math:`x^2/a^2 + y^2/b^2 + z^2/c^2 = 1` (the paper's
    :math:`\Gamma(0)` is ``axes = (1, 0.5, 1)``), vertices on it.

    An icosphere scaled along the axes, then ``relax`` sweeps of tangential Laplacian
    smoothing, each vertex moved half way to the mean of its neighbours in the
    ellipsoid's tangent plane and scaled back onto it along the ray from the centre:
    scaling alone squeezes the triangles along the short axis (smallest angle 29°, edge
    ratio 2.4 at ``level = 3``); after the default ``15 * 2**level`` sweeps the smallest
    angle is 50° at levels 2 and 3, 45° at level 4.
    """
    X, F = icosphere(level)
    ax = np.asarray(axes, dtype=float)
    X = X * ax
    E = edges(F)
    i = np.concatenate((E[:, 0], E[:, 1]))
    k = np.concatenate((E[:, 1], E[:, 0]))
    deg = np.bincount(i, minlength=len(X))[:, None]
    for _ in range(15 * 2 ** int(level) if relax is None else int(relax)):
        mean = np.stack([np.bincount(i, weights=X[k, c], minlength=len(X))
                         for c in range(3)], axis=1) / deg
        n = X / ax ** 2
        n /= np.linalg.norm(n, axis=1)[:, None]
        d = 0.5 * (mean - X)
        X = X + d - np.einsum("ij,ij->i", d, n)[:, None] * n
        X /= np.sqrt(np.sum((X / ax) ** 2, axis=1))[:, None]
    return X, F
