r"""Geometry of a closed triangulated surface :math:`\Gamma_h \subset \mathbb{R}^3`.

A surface is a pair ``(X, F)``: ``X`` an ``(N, 3)`` float array of vertices, ``F`` an
``(M, 3)`` int array of triangles :math:`\sigma_i`, each listed counter-clockwise seen
from outside, so that :math:`(X_b - X_a)\times(X_c - X_a)` points outward
(docs/design.md §1.2: :math:`\nu` outward, :math:`\kappa = -2/R` on a sphere).

The P1 surface finite elements of ``equation_ParametricFEM_v_f2`` need three things
from :math:`\Gamma_h^n`: the lumped mass :math:`M_j = \tfrac13|\Lambda_j|`, the cotangent
stiffness matrix :math:`A` (:math:`(\nabla_\Gamma\chi_i, \nabla_\Gamma\chi_j)`) and the
weighted vertex normal :math:`\omega_j`. Everything is vectorised numpy, O(N). Spheres
and ellipsoids to start from are in :mod:`parametric.surface_shapes`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = [
    "cross", "face_vectors", "face_areas", "face_normals", "lumped_mass", "vertex_normals",
    "unit_normals", "voronoi_areas", "cotangent_matrix", "edges", "edge_lengths", "area", "volume",
    "curvature_vector", "curvature", "curvature_integral", "angles", "quality",
]


def cross(a, b) -> np.ndarray:
    """Row-wise cross product of two ``(n, 3)`` arrays (``np.cross`` without its
    axis handling, which costs more than the products on a few thousand rows)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=1)


def face_vectors(X, F) -> np.ndarray:
    r"""Twice the area vector of every triangle, :math:`(X_b - X_a)\times(X_c - X_a)`.

    Parameters
    ----------
    X : (N, 3) array_like
    F : (M, 3) array_like of int

    Returns
    -------
    (M, 3) ndarray
        :math:`2|\sigma_i|\nu_i`.
    """
    X = np.asarray(X, dtype=float)
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    return cross(b - a, c - a)


def face_areas(X, F) -> np.ndarray:
    r"""Triangle areas :math:`|\sigma_i|`."""
    return 0.5 * np.linalg.norm(face_vectors(X, F), axis=1)


def face_normals(X, F) -> np.ndarray:
    r"""Outward unit normals :math:`\nu_i` of the triangles."""
    c = face_vectors(X, F)
    return c / np.linalg.norm(c, axis=1)[:, None]


def _scatter(F, values, n):
    """Sum per-face values onto the three corners: ``out[j] = sum over faces at j``."""
    # bincount, not np.add.at: an order of magnitude faster on a few thousand faces
    idx = np.asarray(F).T.ravel()
    if values.ndim == 1:
        return np.bincount(idx, weights=np.tile(values, 3), minlength=n)
    return np.stack([np.bincount(idx, weights=np.tile(values[:, c], 3), minlength=n)
                     for c in range(values.shape[1])], axis=1)


def lumped_mass(X, F) -> np.ndarray:
    r"""Diagonal of the lumped P1 mass matrix, :math:`M_j = \int_{\Gamma_h}\chi_j
    = \tfrac13 \sum_{\sigma_i \ni X_j} |\sigma_i| = \tfrac13|\Lambda_j|`.

    Returns
    -------
    (N,) ndarray
        :math:`\sum_j M_j = |\Gamma_h|`.
    """
    F = np.asarray(F)
    return _scatter(F, face_areas(X, F), len(X)) / 3.0


def vertex_normals(X, F) -> np.ndarray:
    r"""Weighted vertex normals :math:`\omega_j` of ``equation_ParametricFEM_v_f2``.

    .. math::

        \omega_j = \frac{1}{|\Lambda_j|}\sum_{\sigma_i \ni X_j} \nu_i |\sigma_i|,
        \qquad |\Lambda_j| = \sum_{\sigma_i \ni X_j} |\sigma_i|.

    **Not normalised**, as in the paper: :math:`|\omega_j| = 1 - O(h^2)` on a smooth
    surface. Then :math:`M_j\omega_j = \int_{\Gamma_h}\chi_j\nu`, which is why the lumped
    scheme changes the enclosed volume by exactly :math:`\sum_j M_j V_j` (semi-discretely).
    """
    F = np.asarray(F)
    c = face_vectors(X, F)  # 2|sigma| nu
    num = _scatter(F, 0.5 * c, len(X))
    den = _scatter(F, 0.5 * np.linalg.norm(c, axis=1), len(X))
    return num / den[:, None]


def unit_normals(X, F) -> np.ndarray:
    r""":math:`\omega_j / |\omega_j|`, the unit vertex normals."""
    w = vertex_normals(X, F)
    return w / np.linalg.norm(w, axis=1)[:, None]


def cotangent_matrix(X, F) -> sp.csr_matrix:
    r"""Stiffness matrix :math:`A_{jk} = (\nabla_{\Gamma_h}\chi_j, \nabla_{\Gamma_h}\chi_k)`.

    On each triangle, the entry of the edge :math:`jk` is
    :math:`-\tfrac12\cot\theta` with :math:`\theta` the angle opposite it, so

    .. math::

        A_{jk} = -\tfrac12(\cot\theta_{jk} + \cot\theta'_{jk}),\qquad
        A_{jj} = -\sum_{k\ne j} A_{jk},

    symmetric positive semi-definite, constants in its kernel (the discrete
    Laplace–Beltrami operator is :math:`-M^{-1}A`).

    Returns
    -------
    (N, N) scipy.sparse.csr_matrix
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    n = len(X)
    rows, cols, vals = [], [], []
    for k in range(3):
        o, i, j = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        e1, e2 = X[i] - X[o], X[j] - X[o]
        cot = np.einsum("ij,ij->i", e1, e2) / np.linalg.norm(cross(e1, e2), axis=1)
        w = -0.5 * cot
        rows += [i, j, i, j]
        cols += [j, i, i, j]
        vals += [w, w, -w, -w]
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n))


def edges(F) -> np.ndarray:
    """Unique undirected edges ``(E, 2)`` of a closed, consistently oriented surface,
    each with its smaller vertex first, sorted."""
    F = np.asarray(F, dtype=np.int64)
    a = F.ravel()
    b = F[:, [1, 2, 0]].ravel()
    # each undirected edge is two half-edges; keep the one running from small to large
    # (a closed oriented surface has exactly one), no sort needed
    keep = a < b
    n = int(F.max()) + 1
    key = np.sort(a[keep] * n + b[keep])
    return np.stack((key // n, key % n), axis=1)


def edge_lengths(X, F) -> np.ndarray:
    """Lengths of :func:`edges`."""
    X = np.asarray(X, dtype=float)
    e = edges(F)
    return np.linalg.norm(X[e[:, 1]] - X[e[:, 0]], axis=1)


def area(X, F) -> float:
    r"""Surface area :math:`|\Gamma_h| = \sum_i |\sigma_i|`."""
    return float(face_areas(X, F).sum())


def volume(X, F) -> float:
    r"""Enclosed volume by the divergence theorem,

    .. math::

        |\Omega_h| = \frac16\sum_i X_a\cdot(X_b\times X_c),

    positive for outward-oriented triangles; the vertices are shifted to their mean
    first so that the sum does not cancel far from the origin.
    """
    X = np.asarray(X, dtype=float)
    X = X - X.mean(axis=0)
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, cross(b, c)).sum() / 6.0)


def curvature_vector(X, F) -> np.ndarray:
    r"""Curvature vector :math:`(\kappa\nu)_j` from the discrete Laplace–Beltrami operator.

    :math:`\Delta_\Gamma \mathrm{id} = \kappa\nu` with :math:`\kappa` the sum of the
    principal curvatures (:math:`-2/R` on a sphere, :math:`\nu` outward); tested against
    :math:`\chi_j` with mass lumping,

    .. math::

        M_j (\kappa\nu)_j = -(A X)_j .

    Returns
    -------
    (N, 3) ndarray
    """
    X = np.asarray(X, dtype=float)
    return -(cotangent_matrix(X, F) @ X) / lumped_mass(X, F)[:, None]


def voronoi_areas(X, F) -> np.ndarray:
    r"""Mixed Voronoi areas of the vertices (Meyer, Desbrun, Schröder & Barr 2003).

    On a non-obtuse triangle the corner :math:`o` gets
    :math:`\tfrac18(|e_{oi}|^2\cot\theta_j + |e_{oj}|^2\cot\theta_i)`; on an obtuse one
    half the area at the obtuse corner, a quarter at the others. The sum is
    :math:`|\Gamma_h|`. Dividing :math:`AX` by these instead of the lumped mass is what
    makes the pointwise curvature converge: at the twelve valence-5 vertices of an
    icosphere the lumped mass leaves an error of 0.29 (in :math:`\kappa = -2`) that does
    not shrink with :math:`h`, the Voronoi areas an :math:`O(h^2)` one.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    ang = angles(X, F)
    ar = face_areas(X, F)
    obtuse = ang.max(axis=1) > 0.5 * np.pi
    out = np.zeros(len(X))
    for k in range(3):
        o, i, j = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        va = (np.sum((X[i] - X[o]) ** 2, axis=1) / np.tan(ang[:, (k + 2) % 3])
              + np.sum((X[j] - X[o]) ** 2, axis=1) / np.tan(ang[:, (k + 1) % 3])) / 8.0
        va = np.where(obtuse, np.where(ang[:, k] > 0.5 * np.pi, 0.5 * ar, 0.25 * ar), va)
        out += np.bincount(o, weights=va, minlength=len(X))
    return out


def curvature(X, F) -> np.ndarray:
    r"""Vertex curvature :math:`\kappa_j = -(AX)_j\cdot\hat\omega_j / |V_j|`
    (:math:`-2/R` on a sphere), :math:`\hat\omega_j = \omega_j/|\omega_j|` and
    :math:`|V_j|` the mixed Voronoi area (:func:`voronoi_areas`), which converges at
    order 2 on an icosphere (the lumped mass :math:`M_j` of :func:`curvature_vector`
    does not at irregular vertices).
    """
    X = np.asarray(X, dtype=float)
    AX = cotangent_matrix(X, F) @ X
    return -np.einsum("ij,ij->i", AX, unit_normals(X, F)) / voronoi_areas(X, F)


def curvature_integral(X, F) -> float:
    r"""Lumped :math:`\oint_{\Gamma_h}\kappa\,dA = \sum_j M_j (\kappa\nu)_j\cdot\omega_j
    = -\sum_j (AX)_j\cdot\omega_j` (:math:`-8\pi R` on a sphere).

    The P1 interpolant of :math:`\kappa\nu` tested against :math:`\nu_h` with mass
    lumping, since :math:`M_j\omega_j = \int\chi_j\nu`: the integral with which the
    scheme's volume changes (:math:`\frac{d}{dt}|\Omega_h| = \sum_j M_j\omega_j\cdot\dot
    X_j`), so the volume balance of a curvature flow closes up to the time error.
    """
    X = np.asarray(X, dtype=float)
    AX = cotangent_matrix(X, F) @ X
    return float(-np.einsum("ij,ij->", AX, vertex_normals(X, F)))


def angles(X, F) -> np.ndarray:
    """Interior angles ``(M, 3)`` of the triangles, radians (column k at corner k)."""
    X = np.asarray(X, dtype=float)
    out = np.empty(F.shape)
    for k in range(3):
        o, i, j = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        e1, e2 = X[i] - X[o], X[j] - X[o]
        out[:, k] = np.arctan2(np.linalg.norm(cross(e1, e2), axis=1),
                               np.einsum("ij,ij->i", e1, e2))
    return out


def quality(X, F) -> dict:
    """Mesh quality: smallest and largest angle (degrees), edge-length ratio max/min,
    and the mean edge length."""
    a = np.degrees(angles(X, F))
    ell = edge_lengths(X, F)
    return {"min_angle": float(a.min()), "max_angle": float(a.max()),
            "edge_ratio": float(ell.max() / ell.min()), "mean_edge": float(ell.mean())}
