r"""Cut-cell finite-volume solve of a Poisson problem with Robin data in a triangulated body:
the 3D counterpart of :mod:`parametric.bulk`.

The problem (docs/design.md §6.8) is

.. math::
    \Delta u = f \quad \text{in } \Omega, \qquad
    \frac{\partial u}{\partial \nu} + \frac{u}{\alpha} = g \quad \text{on } \Gamma = \partial\Omega,

with :math:`\Gamma` a closed triangulated surface, :math:`\nu` its outward normal and
:math:`g` given at the vertices and linear on the triangles.

Scheme. On the cut cells of :mod:`parametric.cutcell3d` (centre :math:`x_C`, volume
fraction :math:`\theta_C`, face apertures :math:`a_F`, boundary pieces :math:`p` with area
:math:`|p|`, centroid :math:`x_p` and normal :math:`\nu_p`) the balance of cell :math:`C` is

.. math::
    \sum_{F = C|N} a_F h\,(u_N - u_C)
    + \sum_{p \subset \Gamma \cap C} |p|\,\frac{\alpha g_p - u_C}{\alpha + d_p}
    = f(\bar x_C)\,\theta_C h^3,
    \qquad d_p = \nu_p \cdot (x_p - x_C),

the face flux the two-point difference :math:`a_F h^2 (u_N - u_C)/h`, the Robin flux
that of the boundary value extrapolated along the normal,
:math:`u_\Gamma = (u_C + d_p g_p)/(1 + d_p/\alpha)`, and the source taken at the centroid
:math:`\bar x_C` of :math:`\Omega \cap C`. Negated, the balances are :math:`A u = b`, a
symmetric M-matrix, positive definite through the Robin diagonal, exactly as in 2D.
Tiny cells stay unknowns; cells below ``small`` report the reconstruction at their
centre (the unknowns stay in ``u_fv``).

Solver. The compiled box multigrid of :mod:`parametric.multigrid` is 2D only (nine-point
Galerkin stencils, two indices), so :mod:`parametric.multigrid3d` builds its 3D form as a
pyamg hierarchy: boxes coarsened by three, trilinear interpolation, Galerkin coarse
operators, symmetric Gauss–Seidel, over the kept cells only (the box's decoupled cells
change nothing and would cost four times the work at :math:`h = 0.025`). It is built for
:math:`A` and applied to the Jacobi-scaled :math:`D^{-1/2} A D^{-1/2}`, on which CG stops at
the relative residual ``tol``, the 2D rule. pyamg's Ruge–Stüben (``amg="rs"``) and
smoothed aggregation (``amg="sa"``), built for the scaled system, are the alternatives:
they need fewer iterations (6-11, 7-13, against 11-14) but their setup costs more than
the iterations save (docs/design.md §6.8).

Vertex values come from :func:`parametric.reconstruct3d.reconstruct`, with the
area-weighted vertex normals.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pyamg
import scipy.sparse as sp

from phasetumour.core.errors import SimulationError

from . import multigrid3d
from .cutcell3d import CutCells3D, cut_cells, signed_volume
from .reconstruct3d import reconstruct, vertex_normals

__all__ = ["BulkSolution3D", "assemble", "solve", "default_h"]


@dataclass
class BulkSolution3D:
    r"""Result of :func:`solve`.

    Attributes
    ----------
    vertex_u : ndarray, shape (n,)
        Reconstructed :math:`u` at the surface's vertices.
    centre : ndarray, shape (n_cells, 3)
        Centres of the kept cells.
    u : ndarray
        Cell values: the unknown, or for fractions below ``small`` the reconstruction.
    u_fv : ndarray
        The finite-volume unknowns.
    fraction : ndarray
    h : float
    iterations : int
        CG iterations.
    boundary_u : ndarray
        :math:`u_\Gamma` at the centroid of each boundary piece.
    geometry : CutCells3D
    geometry_seconds, assembly_seconds : float
        Wall times of the geometry and of the matrix.
    setup_seconds, solve_seconds, reconstruction_seconds : float
        Wall times of the hierarchy, of CG, and of the vertex and small-cell values.
    """

    vertex_u: np.ndarray
    centre: np.ndarray
    u: np.ndarray
    u_fv: np.ndarray
    fraction: np.ndarray
    h: float
    iterations: int
    boundary_u: np.ndarray
    geometry: CutCells3D
    geometry_seconds: float
    assembly_seconds: float
    setup_seconds: float
    solve_seconds: float
    reconstruction_seconds: float


def default_h(vertices, faces):
    r"""Default cell size :math:`h = |\Omega|^{1/3}/25` (0.064 on a unit sphere)."""
    return float(abs(signed_volume(vertices, faces)) ** (1.0 / 3.0) / 25.0)


def _piece_offsets(geom, alpha):
    r"""Signed normal offsets :math:`d_p`, limited to :math:`d_p \ge -\alpha/2` (so that
    :math:`\alpha + d_p \ge \alpha/2`; acts only when :math:`h > 0.58\alpha`)."""
    d = np.einsum("ij,ij->i", geom.piece_centroid - geom.centre[geom.piece_cell],
                  geom.piece_normal)
    return np.maximum(d, -0.5 * alpha)


def _piece_data(geom, g):
    """Robin data at the pieces: from the vertices, or a callable ``g(points, normals)``."""
    if callable(g):
        return np.broadcast_to(np.asarray(g(geom.piece_centroid, geom.piece_normal), float),
                               (geom.n_pieces,))
    return geom.vertex_data_at_pieces(g)


def assemble(geometry, alpha, g, f=1.0):
    r"""Matrix and right-hand side of the scheme, :math:`A u = b`:

    .. math::
        A_{CC} = \sum_{F \ni C} a_F h + \sum_{p \subset C} \frac{|p|}{\alpha + d_p}, \quad
        A_{CN} = -a_{C|N} h, \quad
        b_C = \sum_{p \subset C} \frac{|p|\,\alpha g_p}{\alpha + d_p}
        - f(\bar x_C)\,\theta_C h^3.

    Parameters
    ----------
    geometry : CutCells3D
    alpha : float
        :math:`\alpha > 0`.
    g : array_like or callable
        Robin data at the vertices (linear on the triangles), or ``g(points, normals)``
        evaluated at the pieces' centroids with their normals.
    f : float or callable
        Source; a callable ``f(x, y, z)`` is evaluated at the cells' centroids.

    Returns
    -------
    A : scipy.sparse.csr_matrix
    b : ndarray
    """
    geom, n, h = geometry, geometry.n_cells, geometry.h
    alpha = float(alpha)
    if not alpha > 0:
        raise ValueError(f"alpha must be positive, got {alpha}")
    w = geom.piece_area / (alpha + _piece_offsets(geom, alpha))
    if callable(f):
        fc = np.broadcast_to(np.asarray(f(*geom.centroid.T), float), (n,))
    else:
        fc = float(f)
    diag = h * geom.apertures.sum(axis=1) + np.bincount(geom.piece_cell, w, n)
    b = np.bincount(geom.piece_cell, w * alpha * _piece_data(geom, g), n) \
        - fc * geom.fraction * h**3
    a, nb, ap = geom.face_pairs()
    rows = np.concatenate([a, nb, np.arange(n)])
    cols = np.concatenate([nb, a, np.arange(n)])
    A = sp.csr_matrix((np.concatenate([-h * ap, -h * ap, diag]), (rows, cols)), shape=(n, n))
    return A, b


def _preconditioner(A, S, scale, amg, geom):
    r"""One V-cycle as the preconditioner of the scaled system :math:`S = D^{-1/2}AD^{-1/2}`.

    The algebraic hierarchies are built for :math:`S`. The geometric one is built for
    :math:`A`, whose near-null space is the smooth :math:`u` its interpolation
    reproduces (that of :math:`S` is :math:`D^{1/2}u`, not smooth where the cut cells'
    diagonals vary), and applied as :math:`D^{1/2} M_A D^{1/2}`, which approximates
    :math:`S^{-1} = D^{1/2} A^{-1} D^{1/2}`.
    """
    if amg == "geometric":
        cycle = multigrid3d.geometric_solver(A, geom.ijk, geom.shape).aspreconditioner(
            cycle="V")
        root = 1.0 / scale
        return lambda r: root * cycle(root * r)
    if amg == "rs":
        return pyamg.ruge_stuben_solver(S, max_coarse=50).aspreconditioner(cycle="V")
    if amg == "sa":
        return pyamg.smoothed_aggregation_solver(S, symmetry="symmetric",
                                                 max_coarse=50).aspreconditioner(cycle="V")
    raise ValueError(f"amg must be 'geometric', 'rs' or 'sa', got {amg!r}")


def solve(vertices, faces, alpha, g, f=1.0, h=None, tol=1e-10, small=0.25, maxiter=300,
          amg="geometric"):
    r"""Solve :math:`\Delta u = f` in a triangulated body with
    :math:`\partial_\nu u + u/\alpha = g` on its surface.

    Parameters
    ----------
    vertices : array_like, shape (n, 3)
    faces : array_like of int, shape (m, 3)
        Closed surface, counter-clockwise seen from outside.
    alpha : float
        Robin coefficient, :math:`\alpha > 0`.
    g : float, array_like of shape (n,), or callable
        Robin data at the vertices (linear on the triangles), or ``g(points, normals)``
        at the boundary pieces' centroids (to pose data exact on the facets).
    f : float or callable, optional
        Source, default 1; a callable ``f(x, y, z)`` is taken at the cells' centroids.
    h : float, optional
        Cell size; default :func:`default_h`.
    tol : float, optional
        Relative residual of the Jacobi-scaled system at which CG stops.
    small : float, optional
        Fraction below which a cell reports the reconstruction.
    maxiter : int, optional
    amg : {"geometric", "rs", "sa"}, optional
        The hierarchy whose V-cycle preconditions CG: the geometric one of
        :mod:`parametric.multigrid3d` (default), or pyamg's Ruge–Stüben or smoothed
        aggregation.

    Returns
    -------
    BulkSolution3D
    """
    v = np.asarray(vertices, dtype=float)
    fc = np.asarray(faces)
    if not callable(g):
        g = np.array(np.broadcast_to(np.asarray(g, dtype=float), (v.shape[0],)))
    h = default_h(v, fc) if h is None else float(h)
    t0 = time.perf_counter()
    geom = cut_cells(v, fc, h)
    if geom.n_cells == 0:
        raise ValueError(f"the body meets no cell of size h = {h:g} with positive volume")
    t1 = time.perf_counter()
    A, b = assemble(geom, alpha, g, f)
    scale = 1.0 / np.sqrt(A.diagonal())
    S = sp.csr_matrix(A.multiply(scale[:, None]).multiply(scale[None, :]))
    t2 = time.perf_counter()
    preconditioner = _preconditioner(A, S, scale, amg, geom)
    t3 = time.perf_counter()
    y, iterations, residual = multigrid3d.pcg(S, scale * b, preconditioner, tol,
                                              maxiter)
    if not residual <= tol:
        raise SimulationError(f"3D bulk CG did not reach rtol={tol} in {maxiter} "
                              f"iterations (residual {residual:.3g})")
    u_fv = scale * y
    t4 = time.perf_counter()

    gp = _piece_data(geom, g)
    omega = vertex_normals(v, geom.faces)
    if callable(g):
        g_vertex = np.asarray(g(v, omega), float)
    else:
        g_vertex = g
    vertex_u = reconstruct(geom, u_fv, v, alpha, v, omega, g_vertex, small=small)
    u = u_fv.copy()
    has_piece = np.bincount(geom.piece_cell, minlength=geom.n_cells) > 0
    tiny = np.flatnonzero((geom.fraction < small) & has_piece)
    if tiny.size:
        # the Robin row at each tiny cell's largest boundary piece
        order = np.lexsort((-geom.piece_area, geom.piece_cell))
        first = order[np.searchsorted(geom.piece_cell[order], tiny)]
        if callable(g):
            normal = geom.piece_normal[first]
        else:
            # the normal g was made with: vertex data carry the smooth surface's normal,
            # which the facet's differs from at first order in the triangle's size
            normal = np.einsum("ij,ijk->ik", geom.piece_weights[first],
                               omega[geom.faces[geom.piece_triangle[first]]])
            normal /= np.linalg.norm(normal, axis=1)[:, None]
        u[tiny] = reconstruct(geom, u_fv, geom.centre[tiny], alpha,
                              geom.piece_centroid[first], normal, gp[first], small=small)
    d = _piece_offsets(geom, alpha)
    boundary_u = (u_fv[geom.piece_cell] + d * gp) / (1.0 + d / alpha)
    t5 = time.perf_counter()
    return BulkSolution3D(vertex_u=vertex_u, centre=geom.centre, u=u, u_fv=u_fv,
                          fraction=geom.fraction, h=h, iterations=iterations,
                          boundary_u=boundary_u, geometry=geom, geometry_seconds=t1 - t0,
                          assembly_seconds=t2 - t1, setup_seconds=t3 - t2,
                          solve_seconds=t4 - t3, reconstruction_seconds=t5 - t4)
