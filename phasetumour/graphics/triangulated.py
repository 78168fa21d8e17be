r"""The panels of a 3D parametric snapshot (a triangulated front ``X``, ``triangles`` and
uniform cut cells ``x``, ``y``, ``z``, ``h``, ``u``): what :mod:`.surfaces` needs to draw it
as it draws a phase-field snapshot.

- :func:`front_surface`: the front itself as a :class:`~phasetumour.grid.surface.Surface`,
  shaded through its area-weighted vertex normals;
- :func:`front_section`: the section by the plane :math:`z = z_0` as a 2D parametric
  snapshot: the closed curves where the triangles cross the plane (chained from the
  crossing points of the edges, one loop per component) and the cut cells the plane
  crosses, which tile the section as the 2D solver's bulk cells do.
"""

import numpy as np

from ..core.runfile import Snapshot
from ..grid.raster3d import plane_section
from ..grid.surface import Surface

__all__ = ["is_triangulated", "front_surface", "front_section"]


def is_triangulated(snapshot):
    """Whether a 3D snapshot is the parametric solver's (it has ``triangles``)."""
    return "triangles" in snapshot.arrays


def front_surface(snapshot):
    """The snapshot's front, with unit vertex normals (the area-weighted mean of the
    triangles' normals) for the shading."""
    X = np.asarray(snapshot["X"], dtype=float)
    F = np.asarray(snapshot["triangles"], dtype=np.int64)
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    face = np.cross(b - a, c - a)  # twice the area times the outward normal
    normals = np.zeros_like(X)
    for k in range(3):
        np.add.at(normals, F[:, k], face)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    return Surface(X, F, normals)


def _loops(X, F, z0):
    """The closed curves where the triangles cross ``z = z0``, as (n + 1, 2) arrays
    (first point repeated). A vertex on the plane counts as above it, so every crossed
    edge has one end strictly below: its crossing point is one point of one curve,
    shared by the edge's two triangles, and the points chain into loops."""
    above = X[:, 2] >= z0
    edges = np.sort(np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1), axis=2)
    crossed = above[edges[..., 0]] != above[edges[..., 1]]  # (m, 3)
    faces = np.flatnonzero(crossed.sum(axis=1) == 2)
    if faces.size == 0:
        return []
    pairs = edges[faces][crossed[faces]].reshape(-1, 2, 2)  # two crossed edges a face
    keys, inverse = np.unique(pairs.reshape(-1, 2), axis=0, return_inverse=True)
    p, q = X[keys[:, 0]], X[keys[:, 1]]
    s = (z0 - p[:, 2]) / (q[:, 2] - p[:, 2])
    points = p[:, :2] + s[:, None] * (q[:, :2] - p[:, :2])
    ends = inverse.reshape(-1, 2)  # each segment joins two crossing points
    neighbours = [[] for _ in range(len(keys))]
    for i, j in ends:
        neighbours[i].append(j)
        neighbours[j].append(i)
    seen, loops = np.zeros(len(keys), dtype=bool), []
    for start in range(len(keys)):
        if seen[start]:
            continue
        loop, previous, current = [start], -1, start
        seen[start] = True
        while True:
            step = [n for n in neighbours[current] if n != previous]
            if not step or step[0] == start:
                break
            previous, current = current, step[0]
            if seen[current]:
                break
            seen[current] = True
            loop.append(current)
        loops.append(np.vstack([points[loop], points[loop[:1]]]))
    return loops


def front_section(snapshot, z0=0.0):
    """The snapshot cut by ``z = z0`` as a 2D parametric snapshot: ``X`` the longest
    loop, the crossed cells' ``x``, ``y``, ``h``, ``u``; all loops as its interface."""
    s = snapshot
    loops = _loops(np.asarray(s["X"], dtype=float), np.asarray(s["triangles"]), z0)
    x, y, h, u = plane_section(s["x"], s["y"], s["z"], s["h"], s["u"], z0)
    longest = max(loops, key=len)[:-1] if loops else np.zeros((0, 2))
    cut = Snapshot(snapshot.t, {"X": longest, "x": x, "y": y, "h": h, "u": u})
    cut.cache["interface"] = loops
    return cut
