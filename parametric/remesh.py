r"""Mesh quality of a closed triangulated front (docs/design.md §6.9).

The lumped scheme ``equation_ParametricFEM_v_f2`` moves vertices along
:math:`u\omega/\alpha + b\kappa\nu`, which has tangential parts where the mesh is
irregular; over a long run triangles degenerate and edges stretch as the tissue grows.
Four local operations keep every edge near a target length :math:`h`:

* **flips** of edges whose two opposite angles sum to more than :math:`\pi` (Delaunay),
  only across nearly flat edges (dihedral below ``max_dihedral``), where a flip moves
  the surface by the height of a flat tetrahedron;
* **splits** of edges longer than ``hi * h`` at the midpoint lifted onto the surface;
* **collapses** of edges shorter than ``lo * h`` to the lifted midpoint, when the link
  condition holds and no neighbouring triangle turns over;
* **tangential smoothing**: each vertex moves towards the mean of its neighbours in its
  tangent plane, then back onto the local quadric fitted to its neighbours, so that the
  surface (and the volume) moves only at third order in the step.

The midpoint of an edge :math:`ab` is lifted along the mean unit normal by
:math:`\tfrac18(\hat n_b - \hat n_a)\cdot(X_b - X_a)`, the sagitta of the circle with
those end normals (exact on a sphere to :math:`O(h^4)`). Every operation returns the
volume change it caused, so a run can report what remeshing cost the mass balance.
"""

from __future__ import annotations

import numpy as np

from . import surface

__all__ = ["edge_faces", "flip_edges", "split_edges", "collapse_edges", "smooth",
           "remesh"]


def edge_faces(F):
    r"""Edges with their two faces: for each undirected edge :math:`ab`, ``a < b``, the
    face ``f0`` holding the half-edge :math:`a \to b` and ``f1`` holding :math:`b \to a`,
    and the opposite corners ``c`` (of ``f0``) and ``d`` (of ``f1``).

    Raises ``ValueError`` if the surface is not a closed, consistently oriented manifold.
    """
    F = np.asarray(F)
    m = len(F)
    src = F.T.ravel()
    dst = F[:, [1, 2, 0]].T.ravel()
    opp = F[:, [2, 0, 1]].T.ravel()
    face = np.tile(np.arange(m), 3)
    lo, hi = np.minimum(src, dst), np.maximum(src, dst)
    order = np.lexsort((src > dst, hi, lo))
    if len(order) % 2:
        raise ValueError("not a closed surface: an odd number of half-edges")
    p, q = order[0::2], order[1::2]
    if (np.any(lo[p] != lo[q]) or np.any(hi[p] != hi[q]) or np.any(src[p] != lo[p])
            or np.any(src[q] != hi[q])):
        raise ValueError("not a closed, consistently oriented manifold surface")
    return {"a": lo[p], "b": hi[p], "f0": face[p], "f1": face[q], "c": opp[p], "d": opp[q]}


def _lift(X, N, a, b):
    """Edge midpoints lifted onto the surface (the sagitta of the end normals)."""
    n = N[a] + N[b]
    n /= np.linalg.norm(n, axis=1)[:, None]
    s = np.einsum("ij,ij->i", N[b] - N[a], X[b] - X[a]) / 8.0
    return 0.5 * (X[a] + X[b]) + s[:, None] * n


def _angle(X, o, i, j):
    e1, e2 = X[i] - X[o], X[j] - X[o]
    return np.arctan2(np.linalg.norm(surface.cross(e1, e2), axis=1), np.einsum("ij,ij->i", e1, e2))


def _first_free(faces_of_op, nfaces):
    """Greedy selection of operations (in the given order) touching disjoint faces."""
    used = np.zeros(nfaces, dtype=bool)
    keep = []
    for k, fs in enumerate(faces_of_op):
        fs = list(fs)
        if not used[fs].any():
            used[fs] = True
            keep.append(k)
    return np.asarray(keep, dtype=np.int64)


def flip_edges(X, F, *, max_dihedral: float = 0.35):
    """One pass of Delaunay flips across nearly flat edges. Returns ``(F_new, count)``."""
    X = np.asarray(X, dtype=float)
    F = np.array(F)
    E = edge_faces(F)
    a, b, c, d = E["a"], E["b"], E["c"], E["d"]
    nu = surface.face_normals(X, F)
    flat = np.einsum("ij,ij->i", nu[E["f0"]], nu[E["f1"]]) > np.cos(max_dihedral)
    bad = _angle(X, c, a, b) + _angle(X, d, a, b) > np.pi + 1e-9
    valence = np.bincount(F.ravel(), minlength=len(X))
    cand = np.flatnonzero(flat & bad & (c != d) & (valence[a] > 3) & (valence[b] > 3))
    if cand.size == 0:
        return F, 0
    n = len(X)
    existing = set((E["a"] * n + E["b"]).tolist())
    new = np.minimum(c, d) * n + np.maximum(c, d)
    cand = cand[[new[k] not in existing for k in cand]]
    # the two new triangles must face the way the old pair did
    n1 = surface.cross(X[d[cand]] - X[a[cand]], X[c[cand]] - X[a[cand]])
    n2 = surface.cross(X[c[cand]] - X[b[cand]], X[d[cand]] - X[b[cand]])
    ref = nu[E["f0"][cand]] + nu[E["f1"][cand]]
    ok = (np.einsum("ij,ij->i", n1, ref) > 0) & (np.einsum("ij,ij->i", n2, ref) > 0)
    cand = cand[ok]
    sel = cand[_first_free([(E["f0"][k], E["f1"][k]) for k in cand], len(F))] if cand.size \
        else cand
    # two flips must not make the same new edge (possible only around a valence-3 pair)
    sel = sel[np.unique(new[sel], return_index=True)[1]]
    F[E["f0"][sel]] = np.stack((a[sel], d[sel], c[sel]), axis=1)
    F[E["f1"][sel]] = np.stack((b[sel], c[sel], d[sel]), axis=1)
    return F, int(sel.size)


def split_edges(X, F, long: float, values=()):
    """Split the edges longer than ``long`` (longest first, one per face per pass) at
    their lifted midpoints. Returns ``(X_new, F_new, values_new, count)``."""
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    E = edge_faces(F)
    a, b = E["a"], E["b"]
    ell = np.linalg.norm(X[b] - X[a], axis=1)
    cand = np.flatnonzero(ell > long)
    if cand.size == 0:
        return X, F, list(values), 0
    cand = cand[np.argsort(-ell[cand], kind="stable")]
    sel = cand[_first_free([(E["f0"][k], E["f1"][k]) for k in cand], len(F))]
    a, b, c, d = a[sel], b[sel], E["c"][sel], E["d"][sel]
    m = len(X) + np.arange(sel.size)
    P = _lift(X, surface.unit_normals(X, F), a, b)
    F = F.copy()
    F[E["f0"][sel]] = np.stack((a, m, c), axis=1)
    F[E["f1"][sel]] = np.stack((b, m, d), axis=1)
    F = np.vstack((F, np.stack((m, b, c), axis=1), np.stack((m, a, d), axis=1)))
    vals = [np.concatenate((v, 0.5 * (v[a] + v[b]))) for v in values]
    return np.vstack((X, P)), F, vals, int(sel.size)


def collapse_edges(X, F, short: float, long: float, values=(), *, min_cos: float = 0.5):
    """Collapse edges shorter than ``short`` (shortest first) to their lifted midpoints.

    An edge ``ab`` is collapsed only if ``a`` and ``b`` share exactly the two neighbours
    ``c, d`` (the link condition, which keeps the surface a manifold), no vertex of its
    star is touched by another collapse of the pass, every surviving triangle at ``a`` or
    ``b`` keeps its normal within ``arccos(min_cos)`` and no new edge exceeds ``long``.
    Returns ``(X_new, F_new, values_new, count)``.
    """
    X = np.array(X, dtype=float)
    F = np.asarray(F)
    E = edge_faces(F)
    ell = np.linalg.norm(X[E["b"]] - X[E["a"]], axis=1)
    cand = np.flatnonzero(ell < short)
    if cand.size == 0 or len(X) <= 6:
        return X, F, list(values), 0
    cand = cand[np.argsort(ell[cand], kind="stable")]
    n = len(X)
    vf = [[] for _ in range(n)]  # faces at each vertex
    for f, tri in enumerate(F.tolist()):
        for v in tri:
            vf[v].append(f)
    P_all = _lift(X, surface.unit_normals(X, F), E["a"][cand], E["b"][cand])
    nu = surface.face_normals(X, F)
    F = F.copy()
    vals = [np.array(v, dtype=float) for v in values]
    locked = np.zeros(n, dtype=bool)
    dead_f = np.zeros(len(F), dtype=bool)
    dead_v = np.zeros(n, dtype=bool)
    count = 0
    for k, e in enumerate(cand):
        a, b, f0, f1 = E["a"][e], E["b"][e], E["f0"][e], E["f1"][e]
        star = np.unique(F[vf[a] + vf[b]])
        if locked[star].any():
            continue
        ring_a = set(F[vf[a]].ravel().tolist()) - {a}
        ring_b = set(F[vf[b]].ravel().tolist()) - {b}
        if ring_a & ring_b != {E["c"][e], E["d"][e]} or len(ring_a | ring_b) < 4:
            continue
        P = P_all[k]
        others = [f for f in set(vf[a]) | set(vf[b]) if f not in (f0, f1)]
        T = F[others].copy()
        T[T == b] = a
        Y = X[T]
        Y[T == a] = P
        nn = surface.cross(Y[:, 1] - Y[:, 0], Y[:, 2] - Y[:, 0])
        nn /= np.linalg.norm(nn, axis=1)[:, None] + 1e-300
        if np.any(np.einsum("ij,ij->i", nn, nu[others]) < min_cos):
            continue
        if max(np.linalg.norm(X[v] - P) for v in (ring_a | ring_b) - {a, b}) > long:
            continue
        F[others] = T
        X[a] = P
        for v in vals:
            v[a] = 0.5 * (v[a] + v[b])
        dead_f[[f0, f1]] = True
        dead_v[b] = True
        vf[a] = others
        locked[star] = True
        count += 1
    if count == 0:
        return X, F, vals, 0
    F = F[~dead_f]
    new_index = np.cumsum(~dead_v) - 1
    return X[~dead_v], new_index[F], [v[~dead_v] for v in vals], count


def smooth(X, F, relax: float = 0.5):
    r"""One Jacobi sweep of tangential smoothing that stays on the surface.

    With :math:`\hat n_j` the unit vertex normal and :math:`\bar X_j` the mean of the
    neighbours, :math:`X_j` moves by :math:`\delta_j = \lambda (I - \hat n_j\hat n_j^T)
    (\bar X_j - X_j)` and then by :math:`\tfrac12\delta_j^T H_j \delta_j\,\hat n_j`, where
    the symmetric :math:`H_j` is the least-squares fit of the heights
    :math:`(X_k - X_j)\cdot\hat n_j = \tfrac12 t_k^T H_j t_k` of the neighbours
    (:math:`t_k` their tangential offsets): the vertex slides along the local quadric, so
    the surface moves by :math:`O(|\delta|^3)`.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    n = len(X)
    N = surface.unit_normals(X, F)
    E = surface.edges(F)
    i = np.concatenate((E[:, 0], E[:, 1]))
    k = np.concatenate((E[:, 1], E[:, 0]))
    deg = np.bincount(i, minlength=n)
    mean = np.stack([np.bincount(i, weights=X[k, c], minlength=n) for c in range(3)], 1)
    delta = relax * (mean / deg[:, None] - X)
    delta -= np.einsum("ij,ij->i", delta, N)[:, None] * N
    # a tangent frame (e1, e2) at every vertex
    helper = np.where(np.abs(N[:, [0]]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = surface.cross(N, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = surface.cross(N, e1)
    r = X[k] - X[i]
    x, y, h = (np.einsum("ij,ij->i", r, e1[i]), np.einsum("ij,ij->i", r, e2[i]),
               np.einsum("ij,ij->i", r, N[i]))
    # h = (p x^2 + 2 q x y + s y^2) / 2: normal equations per vertex
    phi = np.stack((0.5 * x * x, x * y, 0.5 * y * y), axis=1)
    G = np.zeros((n, 3, 3))
    g = np.zeros((n, 3))
    for r1 in range(3):
        g[:, r1] = np.bincount(i, weights=phi[:, r1] * h, minlength=n)
        for r2 in range(3):
            G[:, r1, r2] = np.bincount(i, weights=phi[:, r1] * phi[:, r2], minlength=n)
    scale = np.trace(G, axis1=1, axis2=2)[:, None, None]
    G += 1e-9 * scale * np.eye(3)
    p, q, s = np.linalg.solve(G, g[:, :, None])[:, :, 0].T
    dx, dy = np.einsum("ij,ij->i", delta, e1), np.einsum("ij,ij->i", delta, e2)
    lift = 0.5 * (p * dx * dx + 2 * q * dx * dy + s * dy * dy)
    return X + delta + lift[:, None] * N


def remesh(X, F, target: float, *, band=(0.6, 1.5), values=(), sweeps: int = 1,
           counters: dict | None = None):
    """Collapse, split, flip and smooth once; record what each did in ``counters``.

    ``counters`` (updated in place if given) accumulates, per operation ``op`` in
    ``("collapse", "split", "flip", "smooth")``, the number ``op``, the signed volume
    change ``dV_op`` and ``absdV_op``, the sum over passes of its absolute value, each
    measured as the change of :func:`parametric.surface.volume` across that operation's
    pass (the operations of one pass touch disjoint triangles).

    Returns
    -------
    X, F : ndarray
    values : list of ndarray
        Per-vertex data carried along (linear at splits, mean at collapses; the
        smoothing's tangential moves, a fraction of an edge, leave them as they are).
    counters : dict
    """
    lo, hi = band
    c = counters if counters is not None else {}
    vals = list(values)

    def record(op, count, v0, v1):
        c[op] = c.get(op, 0) + count
        c["dV_" + op] = c.get("dV_" + op, 0.0) + (v1 - v0)
        c["absdV_" + op] = c.get("absdV_" + op, 0.0) + abs(v1 - v0)

    v0 = surface.volume(X, F)
    X, F, vals, k = collapse_edges(X, F, lo * target, hi * target, vals)
    v1 = surface.volume(X, F)
    record("collapse", k, v0, v1)
    X, F, vals, k = split_edges(X, F, hi * target, vals)
    v2 = surface.volume(X, F)
    record("split", k, v1, v2)
    F, k = flip_edges(X, F)
    v3 = surface.volume(X, F)
    record("flip", k, v2, v3)
    for _ in range(sweeps):
        X = smooth(X, F)
    v4 = surface.volume(X, F)
    record("smooth", sweeps, v3, v4)
    return X, F, vals, c
