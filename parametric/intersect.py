r"""Self-intersection of a closed triangulated surface (docs/design.md §6.9).

The parametric front cannot change topology: a surface about to cross itself stops the
run (:class:`phasetumour.core.errors.SimulationError`), as a crossing polygon does in 2D.
Two signs are checked:

* :func:`inverted_faces`: triangles whose normal turned by more than 90° in one step,
  a local fold (neighbouring triangles overlap; they share vertices, so the pair test
  below does not see it);
* :func:`self_intersections`: pairs of triangles sharing no vertex that intersect. Two
  triangles can meet only if their centroids are closer than the sum of their reaches
  :math:`r_i` (largest centroid-to-corner distance), hence closer than
  :math:`2\max(r_f, r_g)`. The broad phase (``scipy.spatial.cKDTree``) takes all pairs
  closer than :math:`2\bar r`, :math:`\bar r` 1.25 times the median reach, and adds for each
  of the few triangles with :math:`r_f > \bar r` the centroids within :math:`2r_f`, so
  long triangles do not enlarge every search; then the bounding boxes must overlap. The narrow phase
  tests each of the six edges of a pair against the other triangle (Möller–Trumbore),
  which finds every transversal intersection.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from phasetumour.core.errors import SimulationError

from . import surface

__all__ = ["inverted_faces", "self_intersections", "check_surface"]


def inverted_faces(X_old, X_new, F) -> np.ndarray:
    """Indices of the triangles whose normal reversed between ``X_old`` and ``X_new``."""
    n0 = surface.face_vectors(X_old, F)
    n1 = surface.face_vectors(X_new, F)
    return np.flatnonzero(np.einsum("ij,ij->i", n0, n1) <= 0.0)


def _segment_hits(P, Q, A, B, C, eps=1e-12):
    """Whether segments ``PQ`` meet triangles ``ABC`` (row by row), closed sets: a
    crossing exactly through an edge of a triangle (as when two parts of a symmetric
    mesh meet) counts; segments parallel to the triangle's plane are left to the other
    edges of the pair."""
    d = Q - P
    e1, e2 = B - A, C - A
    h = surface.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > eps * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) \
        * np.linalg.norm(d, axis=1)
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = P - A
    u = inv * np.einsum("ij,ij->i", s, h)
    q = surface.cross(s, e1)
    v = inv * np.einsum("ij,ij->i", d, q)
    t = inv * np.einsum("ij,ij->i", e2, q)
    tol = 1e-12
    return ok & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & (t >= -tol) & (t <= 1 + tol)


def self_intersections(X, F) -> np.ndarray:
    """Pairs ``(K, 2)`` of intersecting triangles that share no vertex, each with its
    smaller index first (empty if none)."""
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    if not np.all(np.isfinite(X)):
        return np.array([[0, 0]])
    T = X[F]
    cen = T.mean(axis=1)
    reach = np.linalg.norm(T - cen[:, None, :], axis=2).max(axis=1)
    tree = cKDTree(cen)
    rbar = 1.25 * np.median(reach)
    pairs = tree.query_pairs(2.0 * rbar, output_type="ndarray")
    big = np.flatnonzero(reach > rbar)
    balls = tree.query_ball_point(cen[big], 2.0 * reach[big]) if big.size else []
    sizes = np.fromiter(map(len, balls), dtype=np.int64, count=len(balls))
    bf = np.repeat(big, sizes)
    bg = np.concatenate([np.asarray(b, dtype=np.int64) for b in balls]) if big.size \
        else np.empty(0, dtype=np.int64)
    # keep each pair once: query_pairs has those closer than 2 rbar; of two long
    # triangles that both find each other, the smaller index keeps the pair
    dist = np.linalg.norm(cen[bf] - cen[bg], axis=1)
    found_back = (reach[bg] > rbar) & (dist <= 2.0 * reach[bg])
    once = (dist >= 2.0 * rbar) & (~found_back | (bf < bg))
    f = np.concatenate((pairs[:, 0], bf[once]))
    g = np.concatenate((pairs[:, 1], bg[once]))
    lo, hi = T.min(axis=1), T.max(axis=1)
    box = np.all((lo[f] <= hi[g]) & (lo[g] <= hi[f]), axis=1)
    f, g = f[box], g[box]
    share = (F[f][:, :, None] == F[g][:, None, :]).any(axis=(1, 2))
    f, g = f[~share], g[~share]
    hit = np.zeros(f.size, dtype=bool)
    for s, t in ((f, g), (g, f)):
        A, B, C = X[F[t, 0]], X[F[t, 1]], X[F[t, 2]]
        for k in range(3):
            hit |= _segment_hits(X[F[s, k]], X[F[s, (k + 1) % 3]], A, B, C)
    out = np.stack((f[hit], g[hit]), axis=1)
    return np.sort(out, axis=1)


def check_surface(X, F, t: float, X_old=None) -> None:
    """Raise :class:`~phasetumour.core.errors.SimulationError` naming the time ``t`` if
    the surface folds (against ``X_old``, same triangles) or intersects itself."""

    if X_old is not None:
        bad = inverted_faces(X_old, X, F)
        if bad.size:
            raise SimulationError(
                f"the front folds at t = {t:.6g}: {bad.size} triangle(s) turned over; "
                "the parametric solver cannot change topology (use the phase-field solver)")
    hits = self_intersections(X, F)
    if len(hits):
        raise SimulationError(
            f"the front would intersect itself at t = {t:.6g} ({len(hits)} pair(s) of "
            "triangles cross); the parametric solver cannot change topology "
            "(use the phase-field solver)")
