r"""The integral of the mean curvature over the zero level surface in 3D.

In 3D :math:`\oint_\Gamma\kappa\,dA` (:math:`\kappa` the sum of the principal curvatures,
:math:`-2/R` on a sphere) is not fixed by the topology as in the plane, and it enters the
mass balance (docs/design.md §2.6) whenever :math:`\gamma > 0`. It is measured on the
band, where the diffuse profile :math:`\varphi = \sin(d/\varepsilon)` gives back a
distance

.. math::
    d = \varepsilon \arcsin\varphi, \qquad
    \kappa = \nabla\cdot\frac{\nabla d}{|\nabla d|}
      = \frac{|\nabla d|^2\Delta d - \nabla d^{\mathsf T}(\nabla\nabla d)\nabla d}{|\nabla d|^3},

the curvature of the level surface of :math:`d` through each cell, from second-order
central differences on the finest cells (19 points: faces and edges). It is averaged
with the diffuse delta of the perimeter, :math:`\delta(\varphi)`:

.. math::
    \oint_\Gamma\kappa\,dA \approx \int\delta(\varphi)\,dx
      \cdot\frac{\sum_c \kappa_c\,\delta(\varphi_c)\,h^3}{\sum_c \delta(\varphi_c)\,h^3},

the sums over the cells whose whole stencil lies in the band (at the band's edges
:math:`\arcsin` saturates). Across the band, the level surfaces of a sphere have
:math:`\kappa\,dA \propto R - s` at distance :math:`s`, odd about the interface, so the
symmetric weight gives :math:`-8\pi R` with no :math:`O(\varepsilon)` error.
"""

import numpy as np

from ..core.jit import jit


@jit
def _edge(nb, band, c, first, second):
    """The cell two face steps from ``c`` (``first`` then ``second``, columns of
    ``nb``), or -1 when either is missing or outside the band."""
    n = nb[c, first]
    if n < 0 or not band[n]:
        return -1
    n = nb[n, second]
    if n < 0 or not band[n]:
        return -1
    return n


@jit
def curvature_sums(nb, level, d, band, finest, h, c_delta, phi):
    r""":math:`\sum\kappa_c\delta_c` and :math:`\sum\delta_c` (times :math:`h^3`) over the
    finest cells whose 19-point stencil lies in ``band``; ``nb`` the grid's
    :attr:`~phasetumour.grid.tree.Tree.face_neighbours`, ``d`` the distance of the
    profile, ``h`` the finest size."""
    total, weight = 0.0, 0.0
    for c in range(level.size):
        if not band[c] or level[c] != finest:
            continue
        xm, xp, ym, yp, zm, zp = nb[c, 0], nb[c, 1], nb[c, 2], nb[c, 3], nb[c, 4], nb[c, 5]
        if min(xm, xp, ym, yp, zm, zp) < 0:
            continue
        if not (band[xm] and band[xp] and band[ym] and band[yp] and band[zm] and band[zp]):
            continue
        # edges: (x, y) from the x neighbours, (x, z) likewise, (y, z) from the y ones
        pp, pm, mp, mm = _edge(nb, band, c, 1, 3), _edge(nb, band, c, 1, 2), \
            _edge(nb, band, c, 0, 3), _edge(nb, band, c, 0, 2)
        qp, qm, rp, rm = _edge(nb, band, c, 1, 5), _edge(nb, band, c, 1, 4), \
            _edge(nb, band, c, 0, 5), _edge(nb, band, c, 0, 4)
        sp, sm, tp, tm = _edge(nb, band, c, 3, 5), _edge(nb, band, c, 3, 4), \
            _edge(nb, band, c, 2, 5), _edge(nb, band, c, 2, 4)
        if min(pp, pm, mp, mm, qp, qm, rp, rm, sp, sm, tp, tm) < 0:
            continue
        dc = d[c]
        dx = (d[xp] - d[xm]) / (2 * h)
        dy = (d[yp] - d[ym]) / (2 * h)
        dz = (d[zp] - d[zm]) / (2 * h)
        dxx = (d[xp] - 2 * dc + d[xm]) / (h * h)
        dyy = (d[yp] - 2 * dc + d[ym]) / (h * h)
        dzz = (d[zp] - 2 * dc + d[zm]) / (h * h)
        dxy = (d[pp] - d[pm] - d[mp] + d[mm]) / (4 * h * h)
        dxz = (d[qp] - d[qm] - d[rp] + d[rm]) / (4 * h * h)
        dyz = (d[sp] - d[sm] - d[tp] + d[tm]) / (4 * h * h)
        g2 = dx * dx + dy * dy + dz * dz
        if g2 == 0.0:
            continue
        kappa = ((dyy + dzz) * dx * dx + (dxx + dzz) * dy * dy + (dxx + dyy) * dz * dz
                 - 2.0 * (dx * dy * dxy + dx * dz * dxz + dy * dz * dyz)) / g2 ** 1.5
        w = c_delta * (1.0 - phi[c] * phi[c]) * h * h * h
        total += kappa * w
        weight += w
    return total, weight


def level_set_curvature(d, h):
    r"""Reference: :math:`\nabla\cdot(\nabla d/|\nabla d|)` of a uniform 3D array ``d``
    (spacing ``h``) by the same compact central differences, on its interior points."""

    def at(a, b, c):  # d shifted by (a, b, c), on the interior
        n = d.shape
        return d[1 + a:n[0] - 1 + a, 1 + b:n[1] - 1 + b, 1 + c:n[2] - 1 + c]

    unit = np.eye(3, dtype=int)
    g = [(at(*unit[a]) - at(*-unit[a])) / (2 * h) for a in range(3)]
    hess = [[None] * 3 for _ in range(3)]
    for a in range(3):
        hess[a][a] = (at(*unit[a]) - 2 * at(0, 0, 0) + at(*-unit[a])) / (h * h)
        for b in range(a + 1, 3):
            p, m = unit[a] + unit[b], unit[a] - unit[b]
            hess[a][b] = hess[b][a] = (at(*p) - at(*m) - at(*-m) + at(*-p)) / (4 * h * h)
    g2 = sum(gi * gi for gi in g)
    lap = sum(hess[a][a] for a in range(3))
    quad = sum(g[a] * hess[a][b] * g[b] for a in range(3) for b in range(3))
    with np.errstate(invalid="ignore", divide="ignore"):
        return (g2 * lap - quad) / g2 ** 1.5


def mean_curvature_integral(grid, phi, epsilon, perimeter):
    r""":math:`\oint_\Gamma\kappa\,dA` of the zero level surface of ``phi`` on an octree
    (``perimeter`` the diffuse :math:`\int\delta(\varphi)`), or NaN if no cell of the
    band has its whole stencil in it."""
    phi = np.ascontiguousarray(phi, dtype=np.float64)
    band = np.abs(phi) < 1.0
    d = epsilon * np.arcsin(np.clip(phi, -1.0, 1.0))
    total, weight = curvature_sums(grid.face_neighbours, grid.level, d, band, grid.max_level,
                                   2.0 * grid.box / 2**grid.max_level,
                                   2.0 / (np.pi * epsilon), phi)
    return perimeter * total / weight if weight > 0 else float("nan")
