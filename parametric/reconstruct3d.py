r"""Second-order values at points of a triangulated surface from 3D cut-cell values: a
weighted least-squares quadratic with one Robin row, the 3D form of
:mod:`parametric.reconstruct`.

At each point :math:`P` the quadratic in :math:`\xi = (x - P)/h`,

.. math::
    q(\xi) = c_0 + c_1\xi + c_2\eta + c_3\zeta + c_4\xi^2 + c_5\xi\eta + c_6\xi\zeta
    + c_7\eta^2 + c_8\eta\zeta + c_9\zeta^2 ,

is fitted to the values of the kept cells whose centres lie within ``radius`` cells
(weight :math:`e^{-|\xi|^2/2}`, a hundred times less for fractions below ``small``), plus
the row :math:`h\,(\partial_n q + q/\alpha) = h\,g_R` at the Robin point :math:`R` with normal
:math:`n`, weight ``robin_weight``. The normal equations, in the scaled variables, get a
ridge of :math:`10^{-10}` times their trace. The value is :math:`c_0 = q(P)`.

:func:`fit_values` is the compiled fit (a :math:`10 \times 10` Cholesky solve per point);
:func:`reconstruct_reference` the same in batched numpy, its reference.
"""

import numpy as np

from phasetumour.core.jit import jit

from .reconstruct import add_row, solve_normal

__all__ = ["reconstruct", "reconstruct_reference", "fit_values", "vertex_normals"]


def vertex_normals(vertices, faces):
    """Unit normals at the vertices: the area-weighted mean of the triangles' normals."""
    x = vertices[faces]
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    out = np.zeros_like(vertices)
    for m in range(3):
        np.add.at(out, faces[:, m], n)
    return out / np.linalg.norm(out, axis=1)[:, None]


@jit
def _basis(x, y, z, row):
    row[0], row[1], row[2], row[3] = 1.0, x, y, z
    row[4], row[5], row[6] = x * x, x * y, x * z
    row[7], row[8], row[9] = y * y, y * z, z * z


@jit
def _robin_row(x, y, z, ex, ey, ez, s, row):
    r"""The row of :math:`h\,(\partial_n q + q/\alpha)` at :math:`(x, y, z)`, with
    :math:`s = h/\alpha`."""
    _basis(x, y, z, row)
    for a in range(10):
        row[a] *= s
    row[1] += ex
    row[2] += ey
    row[3] += ez
    row[4] += 2.0 * x * ex
    row[5] += y * ex + x * ey
    row[6] += z * ex + x * ez
    row[7] += 2.0 * y * ey
    row[8] += z * ey + y * ez
    row[9] += 2.0 * z * ez


@jit
def fit_values(points, robin, normals, data_g, origin, h, index, centre, fraction, u,
               alpha, small, radius, robin_weight, out):
    """``out[m]``: the constant of the fit at ``points[m]`` (see the module notes);
    ``robin`` in scaled variables from the point, ``data_g`` the Robin data times h."""
    k = int(np.ceil(radius))
    n0, n1, n2 = index.shape
    s = h / alpha
    normal = np.empty((10, 10))
    rhs = np.empty(10)
    row = np.empty(10)
    for m in range(points.shape[0]):
        normal[:, :] = 0.0
        rhs[:] = 0.0
        c0 = np.floor((points[m] - origin) / h)
        for ii in range(int(c0[0]) - k, int(c0[0]) + k + 1):
            if ii < 0 or ii >= n0:
                continue
            for jj in range(int(c0[1]) - k, int(c0[1]) + k + 1):
                if jj < 0 or jj >= n1:
                    continue
                for kk in range(int(c0[2]) - k, int(c0[2]) + k + 1):
                    if kk < 0 or kk >= n2:
                        continue
                    c = index[ii, jj, kk]
                    if c < 0:
                        continue
                    x = (centre[c, 0] - points[m, 0]) / h
                    y = (centre[c, 1] - points[m, 1]) / h
                    z = (centre[c, 2] - points[m, 2]) / h
                    r2 = x * x + y * y + z * z
                    if r2 > radius * radius:
                        continue
                    w = np.exp(-0.5 * r2)
                    if fraction[c] < small:
                        w *= 1e-2
                    _basis(x, y, z, row)
                    add_row(normal, rhs, row, w, u[c])
        _robin_row(robin[m, 0], robin[m, 1], robin[m, 2], normals[m, 0], normals[m, 1],
                   normals[m, 2], s, row)
        add_row(normal, rhs, row, robin_weight, data_g[m])
        solve_normal(normal, rhs)
        out[m] = rhs[0]


def _arguments(geometry, u, points, robin_points, robin_normals, robin_g):
    h = float(geometry.h)
    points = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    m = points.shape[0]
    robin = np.ascontiguousarray((np.asarray(robin_points, float) - points) / h)
    normals = np.ascontiguousarray(robin_normals, dtype=float).reshape(m, 3)
    data_g = h * np.broadcast_to(np.asarray(robin_g, dtype=float), (m,)).copy()
    u = np.ascontiguousarray(u, dtype=float)
    if u.shape != (geometry.n_cells,):
        raise ValueError(f"u must have one value per kept cell ({geometry.n_cells}), "
                         f"got shape {u.shape}")
    return h, points, robin, normals, data_g, u


def reconstruct(geometry, u, points, alpha, robin_points, robin_normals, robin_g,
                small=0.25, radius=2.5, robin_weight=10.0):
    r"""Second-order values at ``points`` from cell values, one Robin row each.

    Parameters
    ----------
    geometry : CutCells3D
    u : ndarray
        Cell values (finite-volume unknowns), at the cell centres.
    points, robin_points, robin_normals : ndarray, shape (M, 3)
    alpha : float
    robin_g : ndarray, shape (M,)

    Returns
    -------
    ndarray, shape (M,)
    """
    h, points, robin, normals, data_g, u = _arguments(geometry, u, points, robin_points,
                                                      robin_normals, robin_g)
    out = np.empty(points.shape[0])
    fit_values(points, robin, normals, data_g, np.asarray(geometry.origin, float), h,
               np.ascontiguousarray(geometry.index, dtype=np.int64),
               np.ascontiguousarray(geometry.centre, dtype=float),
               np.ascontiguousarray(geometry.fraction, dtype=float), u, float(alpha),
               float(small), float(radius), float(robin_weight), out)
    return out


def reconstruct_reference(geometry, u, points, alpha, robin_points, robin_normals,
                          robin_g, small=0.25, radius=2.5, robin_weight=10.0, chunk=512):
    """The fit of :func:`reconstruct` batched in numpy, ``chunk`` points at a time (the
    reference of the kernel)."""
    geom = geometry
    h, points, robin, normals, data_g, u = _arguments(geom, u, points, robin_points,
                                                      robin_normals, robin_g)
    k = int(np.ceil(radius))
    offsets = np.stack(np.meshgrid(*[np.arange(-k, k + 1)] * 3, indexing="ij"),
                       axis=-1).reshape(-1, 3)
    s = h / alpha
    out = np.empty(points.shape[0])
    for start in range(0, points.shape[0], chunk):
        sl = slice(start, start + chunk)
        p = points[sl]
        ic = np.floor((p - geom.origin) / h).astype(np.int64)[:, None, :] + offsets
        inside = np.all((ic >= 0) & (ic < np.array(geom.shape)), axis=2)
        ic = np.where(inside[..., None], ic, 0)
        cell = np.where(inside, geom.index[ic[..., 0], ic[..., 1], ic[..., 2]], -1)
        valid = cell >= 0
        cell = np.where(valid, cell, 0)
        xi = (geom.centre[cell] - p[:, None, :]) / h
        r2 = np.einsum("ijk,ijk->ij", xi, xi)
        w = np.where(valid & (r2 <= radius**2), np.exp(-0.5 * r2), 0.0)
        w *= np.where(geom.fraction[cell] >= small, 1.0, 1e-2)
        x, y, z = xi[..., 0], xi[..., 1], xi[..., 2]
        M = np.stack([np.ones_like(x), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z],
                     axis=-1)
        rx, ry, rz = robin[sl].T
        ex, ey, ez = normals[sl].T
        one = np.ones_like(rx)
        base = np.stack([one, rx, ry, rz, rx * rx, rx * ry, rx * rz, ry * ry, ry * rz,
                         rz * rz], axis=-1)
        grad = np.stack([0 * one, ex, ey, ez, 2 * rx * ex, ry * ex + rx * ey,
                         rz * ex + rx * ez, 2 * ry * ey, rz * ey + ry * ez, 2 * rz * ez],
                        axis=-1)
        M = np.concatenate([M, (s * base + grad)[:, None, :]], axis=1)
        sw = np.sqrt(np.concatenate([w, np.full((p.shape[0], 1), robin_weight)], axis=1))
        data = np.concatenate([u[cell], data_g[sl, None]], axis=1)
        Mw = M * sw[..., None]
        normal = np.swapaxes(Mw, 1, 2) @ Mw
        ridge = 1e-10 * np.trace(normal, axis1=1, axis2=2)[:, None, None] * np.eye(10)
        coef = np.linalg.solve(normal + ridge, np.swapaxes(Mw, 1, 2) @ (data * sw)[..., None])
        out[sl] = coef[:, 0, 0]
    return out
