r"""Front update of the 3D parametric scheme (``equation_ParametricFEM_v_f2``,
docs/design.md §6.9): a closed triangulated surface moved by
:math:`V = u/\alpha + b\kappa`, :math:`b = \beta + \gamma`.

Testing ``equation_ParametricFEM_v_f2`` (:math:`\beta` replaced by :math:`b`) against the
P1 hat functions with mass lumping gives one sparse system for the three coordinates,

.. math::

    \Big(\frac{1}{\Delta t} M_L + b A\Big) X^{n+1}
    = \frac{1}{\Delta t} M_L X^n + \frac{1}{\alpha} M_L\, (u\,\omega),

:math:`M_L` the lumped mass, :math:`A` the cotangent stiffness matrix and :math:`\omega`
the weighted vertex normals, all of :math:`\Gamma_h^n`
(:mod:`parametric.surface`). The matrix is symmetric positive definite (:math:`A` is
semi-definite, :math:`M_L` positive); one factorisation serves the three right-hand
sides.

Solver: a sparse LU (``scipy.sparse.linalg.splu``) or Jacobi-preconditioned CG started
from the explicit predictor. The matrix is :math:`M_L/\Delta t` plus
:math:`O(b\Delta t/h^2)` relative, so CG converges in a handful of iterations at the
time steps the paper uses; :func:`_benchmark` measures both (numbers in §6.9).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg, splu

from phasetumour.core.errors import SimulationError

from . import surface, surface_shapes

__all__ = ["front_matrix", "surface_step", "step_curvature", "normal_velocity"]


def front_matrix(X, F, b: float, dt: float):
    r"""The matrix :math:`M_L/\Delta t + bA` of :func:`surface_step` and :math:`M_L`.

    Returns
    -------
    K : (N, N) scipy.sparse.csc_matrix
    M : (N,) ndarray
        Lumped mass :math:`M_j = |\Lambda_j|/3`.
    """
    M = surface.lumped_mass(X, F)
    K = sp.diags(M / dt) + b * surface.cotangent_matrix(X, F)
    return sp.csc_matrix(K), M


def _solve(K, rhs, x0, method, rtol):
    if method == "splu":
        return splu(K).solve(rhs)
    if method != "cg":
        raise ValueError(f"unknown method {method!r}: use 'splu' or 'cg'")
    d = K.diagonal()
    pre = sp.linalg.LinearOperator(K.shape, matvec=lambda v: v / d, dtype=float)
    out = np.empty_like(rhs)
    for k in range(rhs.shape[1]):
        out[:, k], info = cg(K, rhs[:, k], x0=x0[:, k], rtol=rtol, atol=0.0, M=pre,
                             maxiter=500)
        if info != 0:
            raise SimulationError(f"front CG did not converge (info {info})")
    return out


def surface_step(X, F, u, alpha: float, b: float, dt: float, *, method: str = "splu",
                 rtol: float = 1e-12) -> np.ndarray:
    r"""One mass-lumped step :math:`X^n \to X^{n+1}` (``equation_ParametricFEM_v_f2``).

    .. math::

        \frac{1}{\Delta t} M_L (X^{n+1} - X^n) + b A X^{n+1}
        = \frac{1}{\alpha} M_L (u\,\omega),

    all of :math:`M_L, A, \omega` from :math:`\Gamma_h^n`. Backward Euler in the curvature
    term, first order in :math:`\Delta t`. Semi-discretely
    :math:`\dot X_j = u_j\omega_j/\alpha + b(\kappa\nu)_j` with
    :math:`(\kappa\nu)_j = -(AX)_j/M_j` (:func:`parametric.surface.curvature_vector`).

    Parameters
    ----------
    X : (N, 3) array_like
        Vertices of :math:`\Gamma_h^n`.
    F : (M, 3) array_like of int
        Outward-oriented triangles.
    u : float or (N,) array_like
        Pressure at the vertices.
    alpha : float
        :math:`\alpha > 0`.
    b : float
        :math:`\beta + \gamma \ge 0`.
    dt : float
        Time step, > 0.
    method : {"splu", "cg"}
        Sparse LU, or Jacobi-preconditioned CG to relative residual ``rtol``.
    rtol : float

    Returns
    -------
    (N, 3) ndarray
        :math:`X^{n+1}`.
    """
    X = np.asarray(X, dtype=float)
    F = np.asarray(F)
    if dt <= 0 or alpha <= 0 or b < 0:
        raise ValueError(f"need dt > 0, alpha > 0, b >= 0; got dt={dt}, alpha={alpha}, b={b}")
    n = len(X)
    u = np.broadcast_to(np.asarray(u, dtype=float), (n,))
    omega = surface.vertex_normals(X, F)
    M = surface.lumped_mass(X, F)
    rhs = (M / dt)[:, None] * X + ((M / alpha) * u)[:, None] * omega
    if b == 0.0:
        return X + (dt / alpha) * u[:, None] * omega
    K = sp.csc_matrix(sp.diags(M / dt) + b * surface.cotangent_matrix(X, F))
    # the explicit predictor is the CG start: X^n plus the pressure part of the motion
    x0 = X + (dt / alpha) * u[:, None] * omega
    return _solve(K, rhs, x0, method, rtol)


def normal_velocity(X, X_new, F, dt: float) -> np.ndarray:
    r"""The step's normal velocity :math:`V_j = (X_j^{n+1} - X_j^n)\cdot\omega_j/\Delta t`,
    :math:`\omega_j` from ``X`` (not normalised, as in the paper's curvature formula)."""
    omega = surface.vertex_normals(X, F)
    return np.einsum("ij,ij->i", np.asarray(X_new) - np.asarray(X), omega) / dt


def step_curvature(X, X_new, F, u, alpha: float, b: float, dt: float) -> np.ndarray:
    r"""Curvature data for the next Robin condition, from the step's own velocity.

    The paper's formula after ``equation_ParametricFEM_v_f2``, :math:`\beta` replaced by
    :math:`b`:

    .. math::

        \kappa_j = \frac1b\Big(\frac{X_j^{n+1} - X_j^n}{\Delta t}\cdot\omega_j
                   - \frac{u_j}{\alpha}\Big),

    with the :math:`\omega_j` (of ``X``) and :math:`u_j` that drove the step. Zeros when
    ``b == 0``. Since :math:`|\omega_j| = 1 - O(h^2)` and the lumped mass is not the
    Voronoi area, this is :math:`-2/R` on a sphere only up to :math:`O(h^2)` on average
    and about 15 % at the valence-5 vertices of an icosphere; the geometric
    :func:`parametric.surface.curvature` converges pointwise.
    """
    n = len(X)
    if b == 0.0:
        return np.zeros(n)
    u = np.broadcast_to(np.asarray(u, dtype=float), (n,))
    return (normal_velocity(X, X_new, F, dt) - u / alpha) / b


def _benchmark(levels=(3, 4, 5), b=0.1, dt=5e-3, repeats=5):
    """Seconds per :func:`surface_step` on icospheres: ``{N: (t_splu, t_cg)}``."""
    import time

    out = {}
    for level in levels:
        X, F = surface_shapes.icosphere(level)
        times = []
        for method in ("splu", "cg"):
            start = time.perf_counter()
            for _ in range(repeats):
                surface_step(X, F, 1.0, 1.0, b, dt, method=method, rtol=1e-10)
            times.append((time.perf_counter() - start) / repeats)
        out[len(X)] = tuple(times)
    return out
