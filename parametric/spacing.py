r"""Vertex spacing control for a closed counter-clockwise polygon.

Two operations, both local and vectorised:

* :func:`respace` keeps every edge length in ``[band[0] * target, band[1] * target]``:
  a short edge is collapsed to one vertex and a long edge is split, the new vertices
  placed on the **circular arc** through the edge's end points whose curvature is the mean
  of the discrete (three-point circle) curvatures at those end points. On a circle the
  new vertices are exactly on the circle; on a smooth curve they are off the curve by
  :math:`O(h^3)`, so the enclosed area changes only by :math:`O(h^4)` per operation
  (inserting on the chord would leave the polygon's area unchanged but the polygon
  would then no longer interpolate the curve: a second-order loss against it).
* :func:`redistribute` moves every vertex along the circle through itself and its two
  neighbours towards the arc midpoint (equal neighbouring edges): a tangential move that
  keeps the shape to third order.

:func:`respace` also repairs what explicit normal motion does at a sharp corner of the
front: grid-scale loops (swallowtails) are cut at their crossing and needle vertices
(turning by more than ``max_turn``) are deleted. Crossings of far-apart parts of the
front are left for :func:`parametric.curve.self_intersects` to report.

Per-vertex data (curvature, pressure, ...) are carried along by linear interpolation.
"""

from __future__ import annotations

import numpy as np

from . import curve

__all__ = ["respace", "redistribute"]

#: Largest half opening angle of an insertion arc (sin of 45 degrees): a larger estimate
#: of curvature times edge length means the corner is not resolved and the arc is
#: flattened to this.
_Z_MAX = np.sqrt(0.5)


def _edge_curvature(X: np.ndarray) -> np.ndarray:
    """Mean of the three-point curvatures at the two ends of every edge."""
    k = curve.curvature(X)
    return 0.5 * (k + curve.shifted(k, -1))


def _arc_points(P, Q, k, s):
    r"""Points at arc fraction ``s`` on the arc from ``P`` to ``Q`` of signed curvature ``k``.

    With chord :math:`\ell`, unit chord :math:`e`, outward normal :math:`n = e^\perp` and
    :math:`z = \min(|k|\ell/2, z_{max})`, half angle :math:`\varphi = \arcsin z`,
    :math:`\psi = \varphi(2s - 1)`:

    .. math::

        x = \frac{\ell}{2}\left(1 + \frac{\sin\psi}{z}\right),\qquad
        y = -\operatorname{sign}(k)\,\frac{\ell}{z}
            \sin\frac{\varphi-\psi}{2}\sin\frac{\varphi+\psi}{2},

    :math:`P + x e + y n` (the limits :math:`z \to 0` are the chord points).
    ``k < 0`` (convex) bulges outward. All arguments broadcast along the first axis.
    """
    d = Q - P
    ell = np.hypot(d[:, 0], d[:, 1])
    e = d / ell[:, None]
    n = np.stack((e[:, 1], -e[:, 0]), axis=1)
    z = np.minimum(0.5 * np.abs(k) * ell, _Z_MAX)
    phi = np.arcsin(z)
    psi = phi * (2.0 * s - 1.0)
    pos = z > 0.0
    zs = np.where(pos, z, 1.0)
    x = 0.5 * ell * (1.0 + np.where(pos, np.sin(psi) / zs, 2.0 * s - 1.0))
    y = np.where(pos, -np.sign(k) * (ell / zs) * np.sin(0.5 * (phi - psi))
                 * np.sin(0.5 * (phi + psi)), 0.0)
    return P + x[:, None] * e + y[:, None] * n


def _as_values(values, n):
    out = []
    for v in values:
        a = np.asarray(v, dtype=float)
        if a.shape[:1] != (n,):
            raise ValueError(f"a per-vertex value array must have length {n}, got {a.shape}")
        out.append(a)
    return out


def _collapse(X, vals, short, min_vertices):
    """Collapse the non-adjacent edges in ``short`` (shortest first) to arc midpoints."""
    n = len(X)
    ell = curve.edge_lengths(X)
    taken = np.zeros(n, dtype=bool)
    chosen = []
    budget = n - min_vertices
    for j in short[np.argsort(ell[short], kind="stable")]:
        if budget <= 0:
            break
        if taken[j] or taken[(j - 1) % n] or taken[(j + 1) % n]:
            continue
        taken[j] = True
        chosen.append(j)
        budget -= 1
    if not chosen:
        return X, vals, False
    sel = np.asarray(chosen)
    nxt = (sel + 1) % n
    k = _edge_curvature(X)[sel]
    M = _arc_points(X[sel], X[nxt], k, np.full(sel.size, 0.5))
    X = X.copy()
    X[sel] = M
    keep = np.ones(n, dtype=bool)
    keep[nxt] = False
    new_vals = []
    for v in vals:
        v = v.copy()
        v[sel] = 0.5 * (v[sel] + v[nxt])
        new_vals.append(v[keep])
    return X[keep], new_vals, True


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _cut_loops(X, vals, max_loop, min_vertices):
    """Cut small loops: edges ``i`` and ``i + k`` (2 <= k <= max_loop) crossing properly.

    The vertices ``i+1 .. i+k`` are replaced by the crossing point.
    """
    n = len(X)
    kmax = min(int(max_loop), n // 2 - 2)
    if kmax < 2 or not curve.self_intersects(X):
        return X, vals, False
    E = curve.shifted(X, -1) - X
    found = []
    idx = np.arange(n)
    for k in range(2, kmax + 1):
        q = (idx + k) % n
        d1 = _cross(E, X[q] - X)
        d2 = _cross(E, X[(q + 1) % n] - X)
        d3 = _cross(E[q], X - X[q])
        d4 = _cross(E[q], X[(idx + 1) % n] - X[q])
        hit = np.flatnonzero((d1 * d2 < 0) & (d3 * d4 < 0))
        for i in hit:
            found.append((k, i, d3[i] / (d3[i] - d4[i])))
    if not found:
        return X, vals, False
    found.sort()
    used = np.zeros(n, dtype=bool)
    drop = np.zeros(n, dtype=bool)
    X = X.copy()
    vals = [v.copy() for v in vals]
    budget = n - min_vertices
    changed = False
    for k, i, s in found:
        span = (i + np.arange(k + 2)) % n
        if used[span].any() or budget < k - 1:
            continue
        used[span] = True
        j = (i + 1) % n
        P = X[i] + s * E[i]
        for v in vals:
            v[j] = (1.0 - s) * v[i] + s * v[j]
        X[j] = P
        drop[span[2:-1]] = True
        budget -= k - 1
        changed = True
    keep = ~drop
    return X[keep], [v[keep] for v in vals], changed


def _remove_spikes(X, vals, max_turn, min_vertices):
    """Delete vertices turning by more than ``max_turn`` (never two neighbours at once)."""
    n = len(X)
    theta = np.abs(curve.turning_angles(X))
    spikes = np.flatnonzero(theta > max_turn)
    if spikes.size == 0 or n <= min_vertices:
        return X, vals, False
    drop = np.zeros(n, dtype=bool)
    budget = n - min_vertices
    for j in spikes[np.argsort(-theta[spikes], kind="stable")]:
        if budget <= 0:
            break
        if drop[(j - 1) % n] or drop[(j + 1) % n]:
            continue
        drop[j] = True
        budget -= 1
    keep = ~drop
    return X[keep], [v[keep] for v in vals], True


def _split(X, vals, m):
    """Split edge ``j`` into ``m[j]`` pieces of equal arc angle."""
    n = len(X)
    total = int(m.sum())
    edge = np.repeat(np.arange(n), m)
    start = np.cumsum(m) - m
    i = np.arange(total) - start[edge]
    s = i / m[edge]
    nxt = (edge + 1) % n
    k = _edge_curvature(X)[edge]
    Y = _arc_points(X[edge], X[nxt], k, s)
    first = i == 0
    Y[first] = X[edge[first]]
    new_vals = [(1.0 - s).reshape((-1,) + (1,) * (v.ndim - 1)) * v[edge]
                + s.reshape((-1,) + (1,) * (v.ndim - 1)) * v[nxt] for v in vals]
    return Y, new_vals


def respace(X, target: float, band=(0.5, 1.6), values=(), *, max_turn: float = 2.6,
            max_loop: int = 8, min_vertices: int = 8, max_passes: int = 20):
    r"""Insert and remove vertices so every edge length lies in ``band * target``.

    Each pass does, in order:

    1. Small loops are cut: when edges :math:`\sigma_i` and :math:`\sigma_{i+k}`,
       :math:`2 \le k \le` ``max_loop``, cross, the vertices :math:`X_{i+1..i+k}` are
       replaced by the crossing point. Such a grid-scale loop is the swallowtail that
       explicit normal motion makes where the front should form a corner (the entropy
       solution discards it); a crossing of far-apart parts of the front (a change of
       topology) is left alone for :func:`parametric.curve.self_intersects` to report.
    2. Vertices whose turning angle exceeds ``max_turn`` (default 2.6 rad ≈ 149°) are
       deleted: such a needle is not a resolved part of a smooth curve but the seed of a
       swallowtail, which explicit normal motion grows at a sharp corner (a concave
       corner of a growing front, where the neighbours overtake the corner vertex whose
       weighted normal :math:`|\omega_j| = \cos(\theta_j/2)` has nearly vanished).
       Deleting it removes the needle's area only, and keeps long runs simple.
    3. Edges shorter than ``band[0] * target`` are collapsed (shortest first, never two
       neighbouring edges in one pass) to the midpoint of their arc; the merged vertex
       takes the mean of the two values.
    4. Edges longer than ``band[1] * target`` are split into
       :math:`m = \operatorname{round}(|\sigma|/\text{target})` pieces (clipped so the
       pieces fit the band, :math:`m \ge 2`) of equal angle on their arc; values are
       interpolated linearly along the edge.

    The arc of an edge has the mean three-point curvature
    (:func:`parametric.curve.curvature`) of its end points, its half opening angle
    capped at 45°. Vertices on a circle stay on it. Old vertices never move except the
    pair merged by a collapse. Repeats (at most ``max_passes`` times) until the band
    holds or nothing changes.

    Parameters
    ----------
    X : (N, 2) array_like
        Counter-clockwise polygon.
    target : float
        Target edge length, > 0.
    band : (float, float)
        Relative bounds ``(lo, hi)`` with ``0 < lo < 1 < hi`` and ``hi >= 2 lo``
        (so a split edge can always fit the band).
    values : sequence of (N, ...) array_like
        Per-vertex data to carry along (e.g. curvature, pressure).
    max_turn : float
        Largest turning angle (radians, in (pi/2, pi]) a vertex may keep; ``np.pi``
        disables the spike removal.
    max_loop : int
        Largest loop (in vertices) that is cut; ``0`` disables loop cutting.
    min_vertices : int
        Never remove vertices below this many.
    max_passes : int
        Bound on the collapse/split passes.

    Returns
    -------
    X_new : (M, 2) ndarray
        Only this when ``values`` is empty.
    values_new : list of ndarray
        Returned as ``(X_new, values_new)`` when ``values`` is given, in the same order.
    """
    X = np.array(X, dtype=float)
    lo, hi = float(band[0]), float(band[1])
    if not (target > 0 and 0 < lo < 1 < hi and hi >= 2 * lo):
        raise ValueError(f"need target > 0 and 0 < lo < 1 < hi with hi >= 2 lo; "
                         f"got target={target}, band={band}")
    if not 0.5 * np.pi < max_turn <= np.pi:
        raise ValueError(f"max_turn must be in (pi/2, pi], got {max_turn}")
    given = len(values) > 0
    vals = _as_values(values, len(X))
    short_len, long_len = lo * target, hi * target
    for _ in range(max_passes):
        X, vals, changed = _cut_loops(X, vals, max_loop, min_vertices)
        X, vals, spiked = _remove_spikes(X, vals, max_turn, min_vertices)
        changed = changed or spiked
        ell = curve.edge_lengths(X)
        short = np.flatnonzero(ell < short_len)
        if short.size and len(X) > min_vertices:
            X, vals, collapsed = _collapse(X, vals, short, min_vertices)
            changed = changed or collapsed
            ell = curve.edge_lengths(X)
        if np.any(ell > long_len):
            ratio = ell / target
            m = np.rint(ratio)
            m = np.clip(m, np.ceil(ell / long_len), np.maximum(np.floor(ell / short_len), 2))
            m = np.where(ell > long_len, np.maximum(m, 2), 1).astype(np.int64)
            X, vals = _split(X, vals, m)
            changed = True
        if not changed:
            break
    return (X, vals) if given else X


def redistribute(X, iterations: int = 1, values=(), *, relax: float = 0.5):
    r"""Tangential smoothing towards equal spacing, keeping the shape.

    Each vertex :math:`X_j` moves along the circle through :math:`X_{j-1}, X_j, X_{j+1}`
    (curvature :math:`k`, the three-point curvature) by the arc length

    .. math::

        d_j = \tfrac{\lambda}{2}\,(A_j - A_{j-1}), \qquad
        A = |\sigma|\,\frac{\arcsin z}{z},\; z = \tfrac12 |k||\sigma|,

    :math:`A_{j-1}, A_j` the arcs to the two neighbours and :math:`\lambda` = ``relax``:
    :math:`\lambda = 1` would equalise the two neighbouring edges; all vertices move
    at once (Jacobi), which damps every spacing mode for :math:`0 < \lambda \le 1`
    (:math:`\lambda = 1/2` damps the highest one completely). The move is
    :math:`d\,\mathrm{sinc}(\delta)\,t + \tfrac{k d^2}{2}\mathrm{sinc}^2(\delta/2)\,\nu`
    with :math:`\delta = |k| d`, :math:`t, \nu` the circle's tangent and outward normal
    at :math:`X_j`, so vertices on a circle stay on it. Vertices turning by more than
    90° (unresolved corners) are left in place. Values are interpolated linearly along
    the edge the vertex moves into.

    Parameters
    ----------
    X : (N, 2) array_like
        Counter-clockwise polygon.
    iterations : int
        Number of Jacobi sweeps.
    values : sequence of (N, ...) array_like
        Per-vertex data to carry along.
    relax : float
        :math:`\lambda \in (0, 1]`.

    Returns
    -------
    X_new : (N, 2) ndarray
        Only this when ``values`` is empty, else ``(X_new, values_new)``.
    """
    X = np.array(X, dtype=float)
    if not 0 < relax <= 1:
        raise ValueError(f"relax must be in (0, 1], got {relax}")
    given = len(values) > 0
    vals = _as_values(values, len(X))
    for _ in range(int(iterations)):
        e = curve.edge_vectors(X)
        ep = curve.shifted(e, 1)
        l2 = np.hypot(e[:, 0], e[:, 1])
        l1 = curve.shifted(l2, 1)
        theta = curve.turning_angles(X)
        k = np.abs(curve.curvature(X))
        ksign = np.sign(curve.curvature(X))
        z1 = np.minimum(0.5 * k * l1, 1.0)
        z2 = np.minimum(0.5 * k * l2, 1.0)
        g1 = np.where(z1 > 0, np.arcsin(z1) / np.where(z1 > 0, z1, 1.0), 1.0)
        g2 = np.where(z2 > 0, np.arcsin(z2) / np.where(z2 > 0, z2, 1.0), 1.0)
        A1, A2 = l1 * g1, l2 * g2
        d = 0.5 * relax * (A2 - A1)
        d = np.where(np.abs(theta) <= 0.5 * np.pi, d, 0.0)
        ang = np.arctan2(ep[:, 1], ep[:, 0]) + theta * A1 / (A1 + A2)
        t = np.stack((np.cos(ang), np.sin(ang)), axis=1)
        nu = np.stack((t[:, 1], -t[:, 0]), axis=1)
        delta = k * d
        ks = ksign * k
        move = ((d * np.sinc(delta / np.pi))[:, None] * t
                + (0.5 * ks * d * d * np.sinc(0.5 * delta / np.pi) ** 2)[:, None] * nu)
        new_vals = []
        for v in vals:
            fwd = np.clip(d / A2, 0.0, 1.0)
            bwd = np.clip(-d / A1, 0.0, 1.0)
            shape = (-1,) + (1,) * (v.ndim - 1)
            new_vals.append(v + fwd.reshape(shape) * (curve.shifted(v, -1) - v)
                            + bwd.reshape(shape) * (curve.shifted(v, 1) - v))
        vals = new_vals
        X = X + move
    return (X, vals) if given else X
