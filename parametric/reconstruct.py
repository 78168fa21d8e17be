r"""Second-order values at points of the polygon from the cut-cell values: a weighted
least-squares quadratic with one Robin row (docs/design.md §6.6).

:func:`reconstruct` fits every point in one compiled pass (:func:`fit_values`, a
:math:`6 \times 6` Cholesky solve per point); :func:`reconstruct_reference` is the same fit
batched in numpy, the reference it is tested against. Measured on a 262-vertex
perturbed ellipse at :math:`h = 0.05` (684 cells): 0.17 ms against 2.6 ms.
"""

import numpy as np

from phasetumour.core.jit import jit

__all__ = ["reconstruct", "reconstruct_reference", "fit_values"]


@jit
def add_row(normal, rhs, row, weight, value):
    """Add the least-squares row ``row`` with weight ``weight`` and datum ``value`` to
    the normal equations (upper triangle of ``normal``) and their right-hand side."""
    n = rhs.size
    for a in range(n):
        wa = weight * row[a]
        rhs[a] += wa * value
        for b in range(a, n):
            normal[a, b] += wa * row[b]


@jit
def solve_normal(normal, rhs):
    """Solve the normal equations in place (``rhs`` becomes the coefficients), their
    diagonal raised by 1e-10 of its trace so that a point with few cells stays solvable:
    Cholesky reading the upper triangle and writing the lower factor."""
    n = rhs.size
    trace = 0.0
    for a in range(n):
        trace += normal[a, a]
    for a in range(n):
        normal[a, a] += 1e-10 * trace
    for a in range(n):
        d = normal[a, a]
        for b in range(a):
            d -= normal[a, b] * normal[a, b]
        d = np.sqrt(d)
        normal[a, a] = d
        for b in range(a + 1, n):
            t = normal[a, b]
            for e in range(a):
                t -= normal[b, e] * normal[a, e]
            normal[b, a] = t / d
    for a in range(n):
        t = rhs[a]
        for b in range(a):
            t -= normal[a, b] * rhs[b]
        rhs[a] = t / normal[a, a]
    for a in range(n - 1, -1, -1):
        t = rhs[a]
        for b in range(a + 1, n):
            t -= normal[b, a] * rhs[b]
        rhs[a] = t / normal[a, a]


@jit
def fit_values(px, py, rx, ry, nx, ny, data_g, origin_x, origin_y, h, index, cell_x, cell_y,
               fraction, u, alpha, small, radius, robin_weight, out):
    r"""``out[m]``: the constant of the fit at point ``m`` (see :func:`reconstruct`).

    The normal equations :math:`(M^T W M + 10^{-10}\,\mathrm{tr}(M^T W M)\,I)\,c = M^T W d`
    in the scaled variables are solved by Cholesky. ``data_g`` is the Robin data times
    :math:`h`.
    """
    k = int(np.ceil(radius))
    n0, n1 = index.shape
    s = h / alpha
    normal = np.empty((6, 6))
    rhs = np.empty(6)
    row = np.empty(6)
    for m in range(px.size):
        normal[:, :] = 0.0
        rhs[:] = 0.0
        i0 = int(np.floor((px[m] - origin_x) / h))
        j0 = int(np.floor((py[m] - origin_y) / h))
        for ii in range(i0 - k, i0 + k + 1):
            if ii < 0 or ii >= n0:
                continue
            for jj in range(j0 - k, j0 + k + 1):
                if jj < 0 or jj >= n1:
                    continue
                c = index[ii, jj]
                if c < 0:
                    continue
                xi = (cell_x[c] - px[m]) / h
                eta = (cell_y[c] - py[m]) / h
                r2 = xi * xi + eta * eta
                if r2 > radius * radius:
                    continue
                w = np.exp(-0.5 * r2)
                if fraction[c] < small:
                    w *= 1e-2
                row[0], row[1], row[2] = 1.0, xi, eta
                row[3], row[4], row[5] = xi * xi, xi * eta, eta * eta
                add_row(normal, rhs, row, w, u[c])
        # the Robin row h (d/dn + 1/alpha) q at R
        x, y, ex, ey = rx[m], ry[m], nx[m], ny[m]
        row[0], row[1], row[2] = s, ex + s * x, ey + s * y
        row[3] = 2.0 * x * ex + s * x * x
        row[4] = y * ex + x * ey + s * x * y
        row[5] = 2.0 * y * ey + s * y * y
        add_row(normal, rhs, row, robin_weight, data_g[m])
        solve_normal(normal, rhs)
        out[m] = rhs[0]


def reconstruct(geometry, u, points, alpha, robin_points, robin_normals, robin_g,
                small=0.25, radius=2.5, robin_weight=10.0):
    r"""Second-order values at ``points`` from cell values, with one Robin row each.

    For every point :math:`P` a quadratic
    :math:`q(\xi, \eta) = c_0 + c_1\xi + c_2\eta + c_3\xi^2 + c_4\xi\eta + c_5\eta^2`,
    :math:`(\xi, \eta) = (x - P)/h`, is fitted in weighted least squares to the values of
    the kept cells within ``radius`` cells (weight :math:`e^{-r^2/(2h^2)}`, divided by 100
    for cells of fraction below ``small``), plus the row
    :math:`h\,(\partial_n q + q/\alpha) = h\,g_R` at the Robin point :math:`R` with normal
    :math:`n`, weighted ``robin_weight``. The normal equations, in the scaled variables
    (well conditioned there), get a ridge of :math:`10^{-10}` times their trace, so that a
    point with fewer than six usable neighbours still gets a value. Returns
    :math:`c_0 = q(P)`.

    Parameters
    ----------
    geometry : CutCells
    u : ndarray
        Cell values (finite-volume unknowns).
    points, robin_points, robin_normals : ndarray, shape (M, 2)
    alpha : float
    robin_g : ndarray, shape (M,)

    Returns
    -------
    ndarray, shape (M,)
    """
    geom, h = geometry, float(geometry.h)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    m = points.shape[0]
    robin = (np.asarray(robin_points, float) - points) / h
    normals = np.asarray(robin_normals, dtype=float).reshape(m, 2)
    data_g = h * np.broadcast_to(np.asarray(robin_g, dtype=float), (m,))
    u = np.ascontiguousarray(u, dtype=float)
    if u.shape != (geom.n_cells,):
        raise ValueError(f"u must have one value per kept cell ({geom.n_cells}), "
                         f"got shape {u.shape}")
    out = np.empty(m)
    c = np.ascontiguousarray
    fit_values(c(points[:, 0]), c(points[:, 1]), c(robin[:, 0]), c(robin[:, 1]),
               c(normals[:, 0]), c(normals[:, 1]), c(data_g), float(geom.origin[0]),
               float(geom.origin[1]), h, c(geom.index, dtype=np.int64), c(geom.x, dtype=float),
               c(geom.y, dtype=float), c(geom.fraction, dtype=float), u, float(alpha),
               float(small), float(radius), float(robin_weight), out)
    return out


def reconstruct_reference(geometry, u, points, alpha, robin_points, robin_normals,
                          robin_g, small=0.25, radius=2.5, robin_weight=10.0):
    """The fit of :func:`reconstruct`, batched in numpy: the reference of the kernel."""
    geom, h = geometry, geometry.h
    points = np.asarray(points, dtype=float)
    ic = np.floor((points - geom.origin) / h).astype(np.int64)
    k = int(np.ceil(radius))
    di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
    ii, jj = ic[:, :1] + di.ravel(), ic[:, 1:] + dj.ravel()
    inside = (ii >= 0) & (ii < geom.shape[0]) & (jj >= 0) & (jj < geom.shape[1])
    cell = np.where(inside, geom.index[np.where(inside, ii, 0), np.where(inside, jj, 0)], -1)
    valid = cell >= 0
    cell = np.where(valid, cell, 0)
    xi = (geom.x[cell] - points[:, :1]) / h
    eta = (geom.y[cell] - points[:, 1:]) / h
    r2 = xi**2 + eta**2
    w = np.where(valid & (r2 <= radius**2), np.exp(-0.5 * r2), 0.0)
    w *= np.where(geom.fraction[cell] >= small, 1.0, 1e-2)
    M = np.stack([np.ones_like(xi), xi, eta, xi**2, xi * eta, eta**2], axis=-1)
    # Robin row h (d/dn + 1/alpha) q at R, in the scaled variables.
    rx, ry = ((np.asarray(robin_points, float) - points) / h).T
    nx, ny = np.asarray(robin_normals, float).T
    s = h / alpha
    rob = np.stack([np.full_like(rx, s), nx + s * rx, ny + s * ry,
                    2 * rx * nx + s * rx**2, ry * nx + rx * ny + s * rx * ry,
                    2 * ry * ny + s * ry**2], axis=-1)
    M = np.concatenate([M, rob[:, None, :]], axis=1)
    sw = np.sqrt(np.concatenate([w, np.full((points.shape[0], 1), robin_weight)], axis=1))
    data = np.concatenate([u[cell], h * np.asarray(robin_g, float)[:, None]], axis=1)
    # Normal equations in the scaled variables (well conditioned there), with a tiny
    # ridge so that a point with fewer than six usable neighbours still gets a value.
    Mw = M * sw[..., None]
    normal = np.swapaxes(Mw, 1, 2) @ Mw
    ridge = 1e-10 * np.trace(normal, axis1=1, axis2=2)[:, None, None] * np.eye(6)
    coef = np.linalg.solve(normal + ridge, np.swapaxes(Mw, 1, 2) @ (data * sw)[..., None])
    return coef[:, 0, 0]
