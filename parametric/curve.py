r"""Geometry of a closed counter-clockwise polygon :math:`\Gamma_h`.

A polygon is an ``(N, 2)`` float array ``X`` of vertices :math:`X_0, \dots, X_{N-1}`,
counter-clockwise, **without** a repeated last vertex; indices are periodic. Edge
:math:`\sigma_j` runs from :math:`X_j` to :math:`X_{j+1}`.

Conventions (docs/design.md §1.2): :math:`\nu` is the outward unit normal, which for a
counter-clockwise polygon is the edge tangent turned clockwise,
:math:`\nu_j = (\sigma_{j,y}, -\sigma_{j,x}) / |\sigma_j|`, and the curvature is
:math:`\kappa = -1/R` on a circle of radius :math:`R` (negative where the curve is convex
seen from inside).

Everything is vectorised numpy, O(N); :func:`self_intersects` uses shapely.
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = [
    "edge_vectors",
    "edge_lengths",
    "edge_normals",
    "vertex_normals",
    "lumped_lengths",
    "turning_angles",
    "area",
    "perimeter",
    "curvature",
    "is_counter_clockwise",
    "self_intersects",
]


def _as_polygon(X) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != 2 or X.shape[0] < 3:
        raise ValueError(f"a polygon is an (N, 2) array with N >= 3, got shape {X.shape}")
    return X


def shifted(a, k):
    """``np.roll(a, k, axis=0)`` for ``k`` = 1 or -1: the previous (1) or next (-1)
    vertex's entry, periodic; a concatenation, five times cheaper than ``np.roll`` on a
    few hundred vertices."""
    a = np.asarray(a)
    if k == -1:
        return np.concatenate((a[1:], a[:1]))
    if k == 1:
        return np.concatenate((a[-1:], a[:-1]))
    raise ValueError(f"k must be 1 or -1, got {k}")


def _rot_cw(v: np.ndarray) -> np.ndarray:
    """Rotate vectors (..., 2) by -90 degrees: (x, y) -> (y, -x)."""
    return np.stack((v[..., 1], -v[..., 0]), axis=-1)


def edge_vectors(X) -> np.ndarray:
    r"""Edge vectors :math:`\sigma_j = X_{j+1} - X_j`.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon, no repeated last vertex.

    Returns
    -------
    (N, 2) ndarray
        Row ``j`` is :math:`X_{j+1} - X_j` (periodic).
    """
    X = _as_polygon(X)
    return shifted(X, -1) - X


def edge_lengths(X) -> np.ndarray:
    r"""Edge lengths :math:`|\sigma_j| = |X_{j+1} - X_j|`.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    (N,) ndarray
    """
    e = edge_vectors(X)
    return np.hypot(e[:, 0], e[:, 1])


def edge_normals(X) -> np.ndarray:
    r"""Outward unit normals :math:`\nu_j` of the edges of a counter-clockwise polygon.

    .. math::

        \nu_j = \frac{(\sigma_{j,y},\, -\sigma_{j,x})}{|\sigma_j|}.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed counter-clockwise polygon.

    Returns
    -------
    (N, 2) ndarray
        Row ``j`` is the normal of edge :math:`\sigma_j` (from :math:`X_j` to :math:`X_{j+1}`).
    """
    e = edge_vectors(X)
    return _rot_cw(e) / np.hypot(e[:, 0], e[:, 1])[:, None]


def vertex_normals(X) -> np.ndarray:
    r"""Weighted vertex normals :math:`\omega_j` of ``equation_ParametricFEM_v_f2``.

    .. math::

        \omega_j = \frac{\nu_{j-1}|\sigma_{j-1}| + \nu_j|\sigma_j|}
                        {|\sigma_{j-1}| + |\sigma_j|}
                 = \frac{(X_{j+1} - X_{j-1})^{\perp}}{|\sigma_{j-1}| + |\sigma_j|},

    with :math:`(x, y)^\perp = (y, -x)`. **Not normalised**, as in the paper:
    :math:`|\omega_j| = \cos(\pi/N)` on a regular N-gon.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed counter-clockwise polygon.

    Returns
    -------
    (N, 2) ndarray
    """
    X = _as_polygon(X)
    chord = shifted(X, -1) - shifted(X, 1)
    ell = edge_lengths(X)
    return _rot_cw(chord) / (ell + shifted(ell, 1))[:, None]


def lumped_lengths(X) -> np.ndarray:
    r"""Mass-lumped vertex lengths :math:`L_j = (|\sigma_{j-1}| + |\sigma_j|)/2`.

    :math:`L_j = \int_{\Gamma_h} \chi_j \, ds`, the diagonal of the lumped mass matrix;
    :math:`\sum_j L_j` is the perimeter.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    (N,) ndarray
    """
    ell = edge_lengths(X)
    return 0.5 * (ell + shifted(ell, 1))


def turning_angles(X) -> np.ndarray:
    r"""Signed exterior (turning) angle :math:`\theta_j \in (-\pi, \pi]` at each vertex.

    The angle from :math:`\sigma_{j-1}` to :math:`\sigma_j`, positive for a left
    (convex, counter-clockwise) turn. A simple closed counter-clockwise polygon has
    :math:`\sum_j \theta_j = 2\pi`.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    (N,) ndarray
    """
    e = edge_vectors(X)
    ep = shifted(e, 1)
    cross = ep[:, 0] * e[:, 1] - ep[:, 1] * e[:, 0]
    dot = ep[:, 0] * e[:, 0] + ep[:, 1] * e[:, 1]
    return np.arctan2(cross, dot)


def area(X) -> float:
    r"""Signed enclosed area (shoelace), positive for a counter-clockwise polygon.

    .. math::

        |\Omega_h| = \tfrac12 \sum_j (x_j y_{j+1} - x_{j+1} y_j).

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    float
    """
    X = _as_polygon(X)
    # Shift to the centroid of the vertices first: avoids cancellation far from 0.
    x = X[:, 0] - X[:, 0].mean()
    y = X[:, 1] - X[:, 1].mean()
    return 0.5 * float(np.dot(x, shifted(y, -1)) - np.dot(shifted(x, -1), y))


def perimeter(X) -> float:
    r"""Perimeter :math:`|\Gamma_h| = \sum_j |\sigma_j|`.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    float
    """
    return float(edge_lengths(X).sum())


def curvature(X, method: str = "circle") -> np.ndarray:
    r"""Discrete vertex curvature, :math:`\kappa = -1/R` on a circle.

    ``method="circle"`` (default): signed inverse radius of the circle through
    :math:`X_{j-1}, X_j, X_{j+1}` (Menger curvature),

    .. math::

        \kappa_j = -\frac{2 \sin\theta_j}{|X_{j+1} - X_{j-1}|}
                 = -\frac{2\, \sigma_{j-1} \times \sigma_j}
                         {|\sigma_{j-1}|\,|\sigma_j|\,|X_{j+1} - X_{j-1}|},

    exact for vertices on a circle whatever their spacing; on a smooth curve the error
    is :math:`O(h^2)` for uniform spacing and :math:`O(|\sigma_j| - |\sigma_{j-1}|)`
    otherwise.

    ``method="angle"``: turning angle over the dual length,
    :math:`\kappa_j = -\theta_j / L_j`; relative error :math:`(\pi/N)^2/6` on a regular
    N-gon, but it stays meaningful at very sharp corners (where the circle through three
    points degenerates, :math:`\sin\theta_j \to 0` as :math:`\theta_j \to \pi`).

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed counter-clockwise polygon.
    method : {"circle", "angle"}

    Returns
    -------
    (N,) ndarray
    """
    X = _as_polygon(X)
    e = edge_vectors(X)
    ep = shifted(e, 1)
    if method == "angle":
        return -turning_angles(X) / lumped_lengths(X)
    if method != "circle":
        raise ValueError(f"unknown curvature method {method!r}: use 'circle' or 'angle'")
    cross = ep[:, 0] * e[:, 1] - ep[:, 1] * e[:, 0]
    ell = np.hypot(e[:, 0], e[:, 1])
    chord = ep + e
    return -2.0 * cross / (ell * shifted(ell, 1) * np.hypot(chord[:, 0], chord[:, 1]))


def is_counter_clockwise(X) -> bool:
    """True when the polygon's signed (shoelace) area is positive.

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon.

    Returns
    -------
    bool
    """
    return area(X) > 0.0


def self_intersects(X) -> bool:
    """True when the closed polygon is not simple (two edges cross or touch).

    Uses shapely's ``LinearRing.is_simple`` (GEOS), O(N log N).

    Parameters
    ----------
    X : (N, 2) array_like
        Vertices of a closed polygon, no repeated last vertex.

    Returns
    -------
    bool
    """
    X = _as_polygon(X)
    if not np.all(np.isfinite(X)):
        return True
    return not shapely.LinearRing(X).is_simple
