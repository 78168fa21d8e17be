r"""``python -m phasetumour compare A.h5 B.h5`` for two 3D runs (a phase-field and a
parametric run of one scenario): their volumes against time and the relative difference,
the Hausdorff distance of their fronts at the snapshot times both stored, and their
sections by :math:`z = 0` overlaid at a few of those times.

The fronts are the phase field's zero surface (:func:`phasetumour.grid.surface.zero_surface`)
and the parametric snapshot's triangles. The distance of two triangulations :math:`A`, :math:`B`,

.. math::
    d_H(A, B) = \max\Big(\sup_{a \in A} \operatorname{dist}(a, B),
    \sup_{b \in B} \operatorname{dist}(b, A)\Big),

is that of dense point sets :math:`P_A \subset A`, :math:`P_B \subset B`
(:func:`sample_triangles`, nearest neighbours both ways through scipy's ``cKDTree``).
Each triangle of longest edge :math:`\ell` is split into :math:`n^2` similar triangles,
:math:`n = \lceil \ell / s \rceil`, and sampled at their corners, so that every point of
it lies within :math:`\delta = s/\sqrt{3}` of a sample (a triangle of longest edge
:math:`\ell'` lies within :math:`\ell'/\sqrt{3}` of its corners). Then
:math:`d_H(P_A, A) \le \delta` and the same for :math:`B`, and by the triangle inequality

.. math::
    |d_H(P_A, P_B) - d_H(A, B)| \le 2\delta = 2 s / \sqrt{3}

(:func:`sampling_bound`). The query side is sampled adaptively (:func:`_directed`:
midpoint splits, the same lattice at :math:`n = 2^k`, only where the maximum can be),
which gives the same bound for a fraction of the queries. By default :math:`s` is a quarter of the shorter of the two
meshes' median edges (the marching cubes' one is about the finest cell).
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial import cKDTree

from . import panels
from .compare import shown_times
from .figures import box_of, under_over
from .surfaces import section, surface

#: The sample spacing as a fraction of the shorter median edge of the two meshes
SPACING = 0.25


def _edges(X, F):
    corners = X[F]
    return np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2)  # (m, 3)


def median_edge(X, F):
    """Median edge length of a triangulation."""
    return float(np.median(_edges(np.asarray(X, float), np.asarray(F))))


def _lattice(n):
    """Barycentric weights (k, 3) of the corners of the n^2 sub-triangles."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    i, j = i[keep], j[keep]
    return np.stack([n - i - j, i, j], axis=1) / n


def sample_triangles(X, F, spacing):
    """Points on the triangles ``X[F]`` with every point of them within
    ``spacing / sqrt(3)`` of one: each triangle's barycentric lattice of step
    ``ceil(longest edge / spacing)``."""
    X, F = np.asarray(X, dtype=float), np.asarray(F, dtype=np.int64)
    if len(F) == 0:
        return np.zeros((0, 3))
    corners = X[F]  # (m, 3, 3)
    n = np.maximum(1, np.ceil(_edges(X, F).max(axis=1) / spacing)).astype(int)
    points = []
    for k in np.unique(n):
        W = _lattice(int(k))
        points.append(np.einsum("pc,mcd->mpd", W, corners[n == k]).reshape(-1, 3))
    return np.vstack(points)


def sampling_bound(spacing):
    """Bound on ``|hausdorff_3d(...) - d_H(A, B)|`` for the spacing ``spacing``."""
    return 2.0 * spacing / np.sqrt(3.0)


def hausdorff_3d(XA, FA, XB, FB, spacing=None):
    """Symmetric Hausdorff distance of two triangulations, within
    :func:`sampling_bound` of ``spacing`` (default: :data:`SPACING` times the shorter
    median edge). Returns ``(distance, spacing)``; nan when either is empty."""
    if len(FA) == 0 or len(FB) == 0:
        return float("nan"), float("nan")
    if spacing is None:
        spacing = SPACING * min(median_edge(XA, FA), median_edge(XB, FB))
    ab = _directed(XA, FA, cKDTree(sample_triangles(XB, FB, spacing)), spacing)
    ba = _directed(XB, FB, cKDTree(sample_triangles(XA, FA, spacing)), spacing)
    return float(max(ab, ba)), float(spacing)


def _split(corners):
    """Each triangle (m, 3, 3) into four by its edges' midpoints."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    ab, bc, ca = 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)
    return np.concatenate([np.stack(t, axis=1) for t in
                           ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])


def _directed(X, F, tree, spacing):
    """``max dist(a, P_B)`` over samples ``a`` of ``X[F]``, ``tree`` that of ``P_B``,
    within ``spacing/sqrt(3)`` of ``sup dist(a, B)``.

    The triangles are split by midpoints (a barycentric lattice of step 2^k) only where
    the maximum can be: the corners' largest distance ``M`` is a lower bound, and no
    point of a triangle of longest edge ``l`` is further from ``P_B`` than its farthest
    corner plus ``(l + spacing)/sqrt(3)``, so the others are dropped; the rest are split
    until ``l <= spacing``. Sampling every triangle instead took 2 minutes a snapshot on
    far apart fronts (6.6 million slow queries)."""
    corners = np.asarray(X, dtype=float)[np.asarray(F, dtype=np.int64)]
    top = 0.0
    while len(corners):
        near = tree.query(corners.reshape(-1, 3), workers=1)[0].reshape(-1, 3)
        top = max(top, float(near.max()))
        longest = np.linalg.norm(corners - np.roll(corners, -1, axis=1), axis=2).max(axis=1)
        keep = (near.max(axis=1) + (longest + spacing) / np.sqrt(3.0) >= top) & (
            longest > spacing)
        corners = _split(corners[keep])
    return top


def front(run, snapshot):
    """The front of a 3D snapshot as (vertices, triangles)."""
    surf = surface(snapshot, box_of(run), 1)
    return surf.vertices, surf.triangles


def distances_3d(a, b, times, spacing=None):
    """Rows ``(t, volume A, volume B, Hausdorff distance, sampling bound)``."""
    rows = []
    for sa, sb in zip(a.nearest(times), b.nearest(times)):
        d, s = hausdorff_3d(*front(a, sa), *front(b, sb), spacing)
        sa.cache.pop(("surface", 1), None)  # a traced surface of 2 million cells is large
        rows.append((sa.t, float(np.interp(sa.t, a.history["t"], a.history["area"])),
                     float(np.interp(sb.t, b.history["t"], b.history["area"])), d,
                     sampling_bound(s)))
    return rows


def compare_figure_3d(a, b, times=None, shown=3, spacing=None):
    """Volumes, their relative difference and the Hausdorff distance on top; the z = 0
    sections of both at up to ``shown`` common times (or ``times``) below."""
    common, times = shown_times(a, b, times, shown)
    rows = distances_3d(a, b, common, spacing)
    under, over = under_over(a, b)
    cuts_u = [section(s) for s in under.nearest(times)]
    cuts_o = [section(s) for s in over.nearest(times)]
    box_u, box_o = box_of(under), box_of(over)
    n = len(cuts_u)
    fig = plt.figure(figsize=(max(3.0 * n, 10.0), 7.0), constrained_layout=True)
    top, bottom = fig.subfigures(2, 1, height_ratios=[1, 1.1])
    ax_v, ax_r, ax_d = top.subplots(1, 3)
    for run in (a, b):
        ax_v.plot(run.history["t"], run.history["area"], label=f"{run.name} ({run.solver})")
    ax_v.set_ylabel("volume")
    ax_v.legend(fontsize=7)
    t = np.asarray(b.history["t"])
    rel = np.interp(t, a.history["t"], a.history["area"]) / np.asarray(b.history["area"]) - 1
    ax_r.plot(t, 100 * rel)
    ax_r.set_ylabel(f"(A - B) / B, %  (A = {a.solver}, B = {b.solver})", fontsize=8)
    r = np.array(rows)
    ax_d.plot(r[:, 0], r[:, 3], "o-", ms=3)
    ax_d.fill_between(r[:, 0], np.maximum(r[:, 3] - r[:, 4], 0), r[:, 3] + r[:, 4],
                      alpha=0.2, label="sampling bound")
    ax_d.legend(fontsize=7)
    ax_d.set_ylabel("Hausdorff distance of the fronts")
    for ax in (ax_v, ax_r, ax_d):
        ax.set_xlabel("t")
        ax.grid(True, alpha=0.3)
    axes = np.atleast_1d(bottom.subplots(1, n))
    xlim, ylim = panels.limits(cuts_u + cuts_o, box_u if box_u else box_o)
    for ax, cu, co in zip(axes, cuts_u, cuts_o):
        panels.draw_interface(ax, cu, box_u, color="black", lw=1.2, label=under.solver)
        panels.draw_interface(ax, co, box_o, color="gold", lw=1.2, label=over.solver)
        panels.finish_axis(ax, xlim, ylim, f"z = 0, t = {cu.t:g}")
    axes[0].legend(loc="lower left", fontsize=7, framealpha=0.8)
    fig.suptitle(f"{under.name} ({under.solver}, black) and {over.name} "
                 f"({over.solver}, gold)", fontsize=10)
    return fig, rows


def format_rows_3d(a, b, rows):
    """The table of :func:`distances_3d` as :func:`.compare.format_rows` prints 2D."""
    lines = [f"{'t':>8} {'volume A':>14} {'volume B':>14} {'(A - B) / B':>12} "
             f"{'Hausdorff':>10} {'+-':>8}    A = {a.name} ({a.solver}), "
             f"B = {b.name} ({b.solver})"]
    for t, va, vb, d, bound in rows:
        lines.append(f"{t:>8g} {va:>14.6g} {vb:>14.6g} {(va - vb) / vb:>+12.2%} "
                     f"{d:>10.4g} {bound:>8.3g}")
    return "\n".join(lines)
