r"""Cut-cell finite-volume solve of a Poisson problem with Robin data on a polygon.

The problem (docs/design.md §6.5, with :math:`g = Q - \beta\kappa` in the tissue model) is

.. math::
    \Delta u = f \quad \text{in } \Omega, \qquad
    \frac{\partial u}{\partial \nu} + \frac{u}{\alpha} = g \quad \text{on } \Gamma = \partial\Omega,

with :math:`\Omega` a counter-clockwise polygon, :math:`\nu` its outward normal and
:math:`g` given at the vertices and linear along the edges.

Scheme. On the cut cells of :mod:`parametric.cutcell` the balance of cell :math:`C` with
centre :math:`x_C`, area fraction :math:`\theta_C` and face apertures :math:`a_F` is

.. math::
    \sum_{F = C|N} a_F\,(u_N - u_C)
    + \sum_{p \subset \Gamma \cap C} |p|\,\frac{\alpha g_p - u_C}{\alpha + d_p}
    = f(\bar x_C)\,\theta_C h^2,
    \qquad d_p = \nu_p \cdot (x_p - x_C),

where the face flux is the two-point difference :math:`a_F h\,(u_N - u_C)/h`, and the
Robin flux of a boundary piece :math:`p` (midpoint :math:`x_p`) uses the boundary value
extrapolated along the normal, :math:`u_\Gamma \approx u_C + d_p\,\partial_\nu u`, which with
the Robin condition gives :math:`u_\Gamma = (u_C + d_p g_p)/(1 + d_p/\alpha)`. The source is
integrated with its value at the centroid :math:`\bar x_C` of :math:`\Omega \cap C` (exact
for linear :math:`f`). Negated, the balances are :math:`A u = b` with :math:`A` a symmetric
M-matrix, positive definite through the Robin diagonal. It is written on the whole box of
the grid, the cells outside the polygon decoupled, and solved by CG preconditioned with
one V-cycle of the geometric multigrid of :mod:`parametric.multigrid` (linear
interpolation, Galerkin coarse levels, no setup to keep), stopping as CG on the symmetric
Jacobi scaling :math:`D^{-1/2} A D^{-1/2}` would at the relative residual ``tol``.

Tiny cut cells are kept as unknowns: Gauss-Seidel, the smoother, treats their rows as
well as any other (CG needs 12 iterations from 700 to 46k cells, fractions down to
1e-10 included; a Ruge-Stuben hierarchy on the Jacobi-scaled system needed 9-18 from 500
to 130k), and the M-matrix structure makes each tiny cell's balance a
consistent weighted average of its neighbours and its boundary data. Merging each cell
of fraction below 0.25 into the neighbour across its widest face was measured and
rejected: the merged cell's fluxes to its other neighbours are no longer two-point
consistent, and the max-norm error fell to first order (fitted slopes 0.4-0.8 on the star
of ``tests/test_bulk.py``, against about 1.9 without merging). Cells below ``small``
(default 0.25) report at their centre the value of the same second-order reconstruction
that gives the vertex values, rather than their own unknown, whose error has a larger
constant (measured: the largest cell error drops by a factor 2-3); the unknowns stay
available as ``u_fv``.

Vertex values. At each vertex :math:`X_j` a quadratic in :math:`(x - X_j)/h` is fitted by
weighted least squares (weights :math:`e^{-r^2/(2h^2)}` within :math:`2.5h`, cells of
fraction below ``small`` weighted 100 times less) to the cell values, with one more
strongly weighted row imposing :math:`\partial_\omega u + u/\alpha = g_j` at :math:`X_j`
(:math:`\omega_j`: :func:`parametric.curve.vertex_normals`, normalised); the fitted constant
is :math:`u_j`.

Accuracy, measured on the manufactured solution of ``tests/test_bulk.py`` (non-convex
three-lobed star, :math:`h` = 0.04 to 0.005): max-norm errors 5.8e-4 to 1.0e-5 at the
vertices and 6.7e-4 to 1.2e-5 over all cells, fitted slopes 1.94 and 1.94. Over 8 random
placements of the same star the fitted slopes were 1.70-2.04 (mean 1.93) and 1.65-1.99
(mean 1.91): per halving the max norm scatters between about 1.5 and 2.2, as the worst
cut configuration shows up or not, while the RMS error converges at order 2.1. On a
disc with the radial solution the error is about 1e-4 at :math:`h = 0.05`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from phasetumour.core.errors import SimulationError

from . import multigrid as mg
from .curve import vertex_normals
from .cutcell import CutCells, cut_cells
from .multigrid import levels
from .reconstruct import reconstruct

__all__ = ["BulkSolution", "assemble", "solve", "reconstruct", "default_h"]


@dataclass
class BulkSolution:
    r"""Result of :func:`solve`.

    Attributes
    ----------
    vertex_u : ndarray, shape (N,)
        Reconstructed :math:`u(X_j)` at the polygon vertices.
    x, y : ndarray
        Centres of the kept cells (fraction > 0).
    u : ndarray
        Cell values at those centres: the finite-volume unknown, or for cells with
        fraction below ``small`` the reconstruction at the centre.
    u_fv : ndarray
        The finite-volume unknowns themselves.
    fraction : ndarray
        Area fractions of the kept cells.
    h : float
        Cell size.
    iterations : int
        CG iterations.
    boundary_u : ndarray
        :math:`u_\Gamma = (u_C + d g)/(1 + d/\alpha)` at the midpoint of each boundary
        piece (``geometry.piece_midpoint``).
    geometry : CutCells
        The cut-cell geometry the solve used.
    geometry_seconds, assembly_seconds, solve_seconds, reconstruction_seconds : float
        Wall times of the cut-cell geometry, of the matrix assembly, of the coarse
        levels and CG, and of the vertex and small-cell reconstruction.
    """

    vertex_u: np.ndarray
    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    u_fv: np.ndarray
    fraction: np.ndarray
    h: float
    iterations: int
    boundary_u: np.ndarray
    geometry: CutCells
    geometry_seconds: float
    assembly_seconds: float
    solve_seconds: float
    reconstruction_seconds: float


def default_h(vertices):
    r"""Default cell size :math:`h = \sqrt{|\Omega|}/50` (0.053 on a disc of radius 1.5)."""
    v = np.asarray(vertices, dtype=float)
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    return float(np.sqrt(abs(area)) / 50.0)


def _piece_offsets(geom, alpha):
    r"""Signed normal offsets :math:`d_p`, limited to :math:`d_p \ge -\alpha/2`.

    The limit keeps :math:`\alpha + d_p \ge \alpha/2 > 0`; it only acts when a cell centre
    lies more than :math:`\alpha/2` outside the boundary, i.e. when :math:`h > 0.7\alpha`.
    """
    c = geom.piece_cell
    d = np.einsum("ij,ij->i", geom.piece_midpoint - np.column_stack([geom.x[c], geom.y[c]]),
                  geom.piece_normal)
    return np.maximum(d, -0.5 * alpha)


def _robin_and_source(geom, alpha, g, f):
    r"""Per boundary piece :math:`|p|/(\alpha + d_p)` and :math:`|p|\,\alpha g_p/(\alpha + d_p)`,
    per kept cell :math:`f(\bar x_C)\,\theta_C h^2`."""
    alpha = float(alpha)
    if not alpha > 0:
        raise ValueError(f"alpha must be positive, got {alpha}")
    n = geom.n_cells
    w = geom.piece_length / (alpha + _piece_offsets(geom, alpha))
    if callable(f):
        fc = np.broadcast_to(np.asarray(f(geom.centroid[:, 0], geom.centroid[:, 1]), float), (n,))
    else:
        fc = float(f)
    return w, w * alpha * geom.vertex_data_at_pieces(g), fc * geom.fraction * geom.h**2


def assemble(geometry, alpha, g, f=1.0):
    r"""Matrix and right-hand side of the cut-cell scheme, :math:`A u = b`.

    .. math::
        A_{CC} = \sum_{F \ni C} a_F + \sum_{p \subset C} \frac{|p|}{\alpha + d_p}, \quad
        A_{CN} = -a_{C|N}, \quad
        b_C = \sum_{p \subset C} \frac{|p|\,\alpha g_p}{\alpha + d_p} - f(\bar x_C)\,\theta_C h^2.

    Parameters
    ----------
    geometry : CutCells
        From :func:`parametric.cutcell.cut_cells`.
    alpha : float
        Robin coefficient, :math:`\alpha > 0`.
    g : array_like, shape (N,)
        Robin data at the vertices, linear along the edges.
    f : float or callable
        Source; a callable is called as ``f(x, y)`` on arrays of cell centroids.

    Returns
    -------
    A : scipy.sparse.csr_matrix
        Symmetric positive definite, ``n_cells`` square.
    b : ndarray
    """
    geom, n = geometry, geometry.n_cells
    w, wg, source = _robin_and_source(geom, alpha, g, f)
    diag = geom.apertures.sum(axis=1) + np.bincount(geom.piece_cell, w, n)
    b = np.bincount(geom.piece_cell, wg, n) - source
    a, nb, ap = geom.faces()
    rows = np.concatenate([a, nb, np.arange(n)])
    cols = np.concatenate([nb, a, np.arange(n)])
    A = sp.csr_matrix((np.concatenate([-ap, -ap, diag]), (rows, cols)), shape=(n, n))
    return A, b


@lru_cache(maxsize=4)
def _multigrid(shape):
    """The box multigrid of a grid of ``shape`` cells, kept: the shape recurs from one
    step to the next, and every solve overwrites its values."""
    return mg.BoxMultigrid(shape)


def _box_system(geom, alpha, g, f):
    """The scheme written into the box multigrid of ``geom``'s grid: the multigrid, the
    right-hand side over the box and the box numbers of the kept cells."""
    nx, ny = geom.shape
    if min(geom.i.min(), geom.j.min()) < 1 or geom.i.max() > nx - 2 or geom.j.max() > ny - 2:
        raise AssertionError("a kept cell lies on the edge of its grid")
    w, wg, source = _robin_and_source(geom, alpha, g, f)
    multigrid = _multigrid((nx, ny))
    rhs = np.empty(nx * ny)
    levels.load(ny, geom.i, geom.j, np.ascontiguousarray(geom.apertures), geom.piece_cell,
                w, wg, source, multigrid.fine_data.ravel(), multigrid.fine_active, rhs)
    box = geom.i * ny + geom.j
    return multigrid, rhs, box


def _solve_box(multigrid, rhs, box, tol, maxiter, guess=None):
    """Coarse levels, then CG from ``guess`` (zero by default) on the kept cells; their
    values and the iterations."""
    multigrid.refresh()
    u = np.zeros(rhs.size)
    if guess is not None:
        u[box] = guess
    iterations, residual = multigrid.cg(rhs, u, tol, maxiter)
    if not residual <= tol:
        # a SimulationError, as the phase field's: the command line reports one met
        # before the run starts as a refused scenario (a RuntimeError was a traceback)
        raise SimulationError(f"bulk CG did not reach rtol={tol} in {maxiter} iterations "
                              f"(residual {residual:.3g})")
    return u[box], iterations


@dataclass
class WarmStart:
    """What :func:`solve` reads of its ``start``: the cut cells and the finite-volume
    values on them."""

    geometry: CutCells
    u_fv: np.ndarray


def warm_start(vertices, h, u_fv):
    """A ``start`` for :func:`solve` made from the finite-volume values ``u_fv`` of a
    solve on the polygon ``vertices`` with cells of size ``h`` (what a run file keeps
    to resume): the cut cells are rebuilt, as that solve built them."""
    geom = cut_cells(np.asarray(vertices, dtype=float), float(h))
    u_fv = np.asarray(u_fv, dtype=float)
    if u_fv.shape != (geom.n_cells,):
        raise ValueError(f"{u_fv.size} values for the {geom.n_cells} cut cells of the polygon")
    return WarmStart(geom, u_fv)


def _guess(geom, start):
    """The values of the solution ``start`` (same ``h``) interpolated onto ``geom``'s cells."""
    old = start.geometry
    if old.h != geom.h:
        raise ValueError(f"start was solved with h = {old.h:g}, not {geom.h:g}")
    out = np.empty(geom.n_cells)
    levels.transfer(float(old.origin[0]), float(old.origin[1]), old.h, old.index,
                     np.ascontiguousarray(start.u_fv, dtype=float), geom.x, geom.y, out)
    return out


def solve(vertices, alpha, g, f=1.0, h=None, tol=1e-10, small=0.25, maxiter=500,
          start=None):
    r"""Solve :math:`\Delta u = f` in a polygon with :math:`\partial_\nu u + u/\alpha = g`.

    Parameters
    ----------
    vertices : array_like, shape (N, 2)
        Counter-clockwise simple polygon.
    alpha : float
        Robin coefficient, :math:`\alpha > 0`.
    g : float or array_like, shape (N,)
        Robin data at the vertices (linear along the edges); in the tissue model
        :math:`g_j = Q - \beta\kappa_j`.
    f : float or callable, optional
        Source, default 1. A callable ``f(x, y)`` is evaluated on arrays of cut-cell
        centroids and integrated as value times cell area (second order).
    h : float, optional
        Cell size; default :func:`default_h`.
    tol : float, optional
        Relative residual at which CG stops.
    small : float, optional
        Fraction below which a cell reports the reconstructed value (see module notes).
    maxiter : int, optional
        CG iterations after which the solve fails with ``RuntimeError``.
    start : BulkSolution, optional
        A solution on a nearby polygon with the same ``h`` (the previous time step's):
        CG starts from its values interpolated onto the new cells
        (:func:`parametric.multigrid.levels.transfer`) instead of zero. The stopping rule is the
        same, so the result is the same to ``tol``; from zero CG takes about 12
        iterations, from the previous step's pressure about 9.

    Returns
    -------
    BulkSolution
    """
    v = np.asarray(vertices, dtype=float)
    g = np.array(np.broadcast_to(np.asarray(g, dtype=float), (v.shape[0],)))
    h = default_h(v) if h is None else float(h)
    t0 = time.perf_counter()
    geom = cut_cells(v, h)
    if geom.n_cells == 0:  # only for a polygon of (numerically) zero area
        raise ValueError(f"the polygon meets no cell of size h = {h:g} with positive area")
    t1 = time.perf_counter()
    system = _box_system(geom, alpha, g, f)
    t2 = time.perf_counter()
    guess = None if start is None else _guess(geom, start)
    u_fv, iterations = _solve_box(*system, tol, maxiter, guess)
    t3 = time.perf_counter()
    omega = vertex_normals(v)
    omega /= np.hypot(omega[:, 0], omega[:, 1])[:, None]
    vertex_u = reconstruct(geom, u_fv, v, alpha, v, omega, g, small=small)

    u = u_fv.copy()
    tiny = np.flatnonzero(geom.fraction < small)
    gp = geom.vertex_data_at_pieces(g)
    if tiny.size:
        # Robin row at each tiny cell's longest boundary piece.
        order = np.lexsort((-geom.piece_length, geom.piece_cell))
        first = order[np.searchsorted(geom.piece_cell[order], tiny)]
        centres = np.column_stack([geom.x[tiny], geom.y[tiny]])
        u[tiny] = reconstruct(geom, u_fv, centres, alpha, geom.piece_midpoint[first],
                              geom.piece_normal[first], gp[first], small=small)
    d = _piece_offsets(geom, alpha)
    boundary_u = (u_fv[geom.piece_cell] + d * gp) / (1.0 + d / alpha)
    t4 = time.perf_counter()
    return BulkSolution(vertex_u=vertex_u, x=geom.x, y=geom.y, u=u, u_fv=u_fv,
                        fraction=geom.fraction, h=h, iterations=iterations,
                        boundary_u=boundary_u, geometry=geom,
                        geometry_seconds=t1 - t0, assembly_seconds=t2 - t1,
                        solve_seconds=t3 - t2, reconstruction_seconds=t4 - t3)
