r"""Front update of the parametric scheme (``equation_ParametricFEM_v_f2``,
docs/design.md §6.2).

The mass-lumped Dziuk step moves the polygon :math:`X^n \to X^{n+1}` under
:math:`V = u/\alpha + b\kappa`, :math:`b = \beta + \gamma`, with the curvature term implicit
and all lengths from the old polygon. Testing ``equation_ParametricFEM_v_f2`` (with
:math:`\beta` replaced by :math:`b`) against the hat function :math:`\chi_j` gives, per
coordinate,

.. math::

    L_j \frac{X_j^{+} - X_j}{\Delta t}
    + b\left[\frac{X_j^{+} - X_{j-1}^{+}}{|\sigma_{j-1}|}
           - \frac{X_{j+1}^{+} - X_j^{+}}{|\sigma_j|}\right]
    = \frac{L_j}{\alpha} u_j \omega_j,

:math:`L_j = (|\sigma_{j-1}| + |\sigma_j|)/2`, :math:`\omega_j` the weighted vertex normal
(:func:`parametric.curve.vertex_normals`). The matrix is symmetric, positive definite and
cyclic tridiagonal; one factorisation serves both coordinates.

Solver: Sherman–Morrison on a banded Cholesky solve (:func:`scipy.linalg.solveh_banded`),
the cyclic corner written as a symmetric rank-one update so the banded part stays
positive definite. Measured (one BLAS thread, whole :func:`front_step` including
assembly): 0.18–0.22 ms at N = 200 and 0.37–0.42 ms at N = 2000, against 0.39–0.54 ms and
2.1 ms when the cyclic matrix is factorised by a sparse LU (``scipy.sparse.linalg.splu``);
:func:`_benchmark` repeats the measurement.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solveh_banded

from . import curve

__all__ = ["front_step", "step_curvature", "front_matrix", "solve_cyclic_spd"]


def front_matrix(X, b: float, dt: float):
    r"""Coefficients of the cyclic tridiagonal system of :func:`front_step`.

    Row :math:`j` reads :math:`c_{j-1} X_{j-1}^+ + d_j X_j^+ + c_j X_{j+1}^+`, with

    .. math::

        d_j = \frac{L_j}{\Delta t} + \frac{b}{|\sigma_{j-1}|} + \frac{b}{|\sigma_j|},
        \qquad c_j = -\frac{b}{|\sigma_j|}.

    Parameters
    ----------
    X : (N, 2) array_like
        The old polygon (counter-clockwise).
    b : float
        :math:`\beta + \gamma \ge 0`.
    dt : float

    Returns
    -------
    diag : (N,) ndarray
        :math:`d_j`.
    off : (N,) ndarray
        :math:`c_j`, coupling vertex ``j`` and ``j + 1`` (``off[-1]`` is the corner
        coupling :math:`X_{N-1}` and :math:`X_0`).
    L : (N,) ndarray
        Lumped lengths :math:`L_j`.
    """
    ell = curve.edge_lengths(X)
    ell_prev = curve.shifted(ell, 1)
    L = 0.5 * (ell + ell_prev)
    inv = b / ell
    diag = L / dt + inv + curve.shifted(inv, 1)
    return diag, -inv, L


def solve_cyclic_spd(diag, off, rhs) -> np.ndarray:
    r"""Solve a symmetric positive definite cyclic tridiagonal system.

    The matrix has diagonal ``diag``, ``A[j, j+1] = A[j+1, j] = off[j]`` for
    ``j < N - 1`` and corners ``A[0, N-1] = A[N-1, 0] = off[N-1]``. Writing
    :math:`A = T + g\, w w^T` with :math:`g = -d_0 < 0`,
    :math:`w = e_0 + (c_{N-1}/g)\, e_{N-1}`, :math:`T` is tridiagonal and positive
    definite (:math:`T = A + |g| w w^T`); Sherman–Morrison then gives
    :math:`x = y - \frac{g\,(w\cdot y)}{1 + g\,(w\cdot z)} z` from :math:`Ty = r`,
    :math:`Tz = w`, all columns in one banded Cholesky solve.

    Parameters
    ----------
    diag : (N,) array_like
    off : (N,) array_like
    rhs : (N,) or (N, k) array_like

    Returns
    -------
    ndarray
        Same shape as ``rhs``.
    """
    diag = np.asarray(diag, dtype=float)
    off = np.asarray(off, dtype=float)
    rhs = np.asarray(rhs, dtype=float)
    n = diag.size
    vector = rhs.ndim == 1
    R = rhs[:, None] if vector else rhs
    corner = off[-1]
    if n < 3:
        raise ValueError("a cyclic tridiagonal system needs N >= 3")
    if corner == 0.0:
        ab = np.empty((2, n))
        ab[0, 0] = 0.0
        ab[0, 1:] = off[:-1]
        ab[1] = diag
        x = solveh_banded(ab, R, lower=False, check_finite=False)
        return x[:, 0] if vector else x
    g = -diag[0]
    ab = np.empty((2, n))
    ab[0, 0] = 0.0
    ab[0, 1:] = off[:-1]
    ab[1] = diag
    ab[1, 0] -= g
    ab[1, -1] -= corner * corner / g
    B = np.empty((n, R.shape[1] + 1))
    B[:, :-1] = R
    B[:, -1] = 0.0
    B[0, -1] = 1.0
    B[-1, -1] = corner / g
    Y = solveh_banded(ab, B, lower=False, check_finite=False)
    z = Y[:, -1]
    y = Y[:, :-1]
    wy = y[0] + (corner / g) * y[-1]
    wz = z[0] + (corner / g) * z[-1]
    x = y - np.outer(z, g * wy / (1.0 + g * wz))
    return x[:, 0] if vector else x


def front_step(X, u, alpha: float, b: float, dt: float) -> np.ndarray:
    r"""One mass-lumped Dziuk step :math:`X^n \to X^{n+1}` (``equation_ParametricFEM_v_f2``).

    Solves, for both coordinates at once,

    .. math::

        L_j \frac{X_j^{+} - X_j}{\Delta t}
        + b\left[\frac{X_j^{+} - X_{j-1}^{+}}{|\sigma_{j-1}|}
               - \frac{X_{j+1}^{+} - X_j^{+}}{|\sigma_j|}\right]
        = \frac{L_j}{\alpha} u_j \omega_j,

    lengths :math:`|\sigma_j|`, :math:`L_j` and normals :math:`\omega_j` from the old
    polygon. On a circle with ``u = 0`` the semi-discrete scheme gives exactly
    :math:`R R' = -b` (the normal velocity :math:`b\kappa`); the time discretisation is
    backward Euler, first order in :math:`\Delta t`.

    Parameters
    ----------
    X : (N, 2) array_like
        Old polygon, counter-clockwise.
    u : float or (N,) array_like
        Pressure at the vertices.
    alpha : float
        :math:`\alpha > 0`.
    b : float
        :math:`\beta + \gamma \ge 0`.
    dt : float
        Time step, > 0.

    Returns
    -------
    (N, 2) ndarray
        The new polygon :math:`X^{n+1}`.
    """
    X = np.asarray(X, dtype=float)
    if dt <= 0 or alpha <= 0 or b < 0:
        raise ValueError(f"need dt > 0, alpha > 0, b >= 0; got dt={dt}, alpha={alpha}, b={b}")
    n = len(X)
    u = np.broadcast_to(np.asarray(u, dtype=float), (n,))
    diag, off, L = front_matrix(X, b, dt)
    omega = curve.vertex_normals(X)
    rhs = (L / dt)[:, None] * X + ((L / alpha) * u)[:, None] * omega
    if b == 0.0:
        return rhs / diag[:, None]
    return solve_cyclic_spd(diag, off, rhs)


def step_curvature(X, X_new, u, alpha: float, b: float, dt: float,
                   beta: float | None = None, gamma: float | None = None) -> np.ndarray:
    r"""Curvature data for the next Robin condition, from the step's own velocity.

    From :math:`V = u/\alpha + b\kappa` (``equation_ParametricFEM_v_f2`` and the
    curvature formula after it, :math:`\beta` replaced by :math:`b = \beta + \gamma`):

    .. math::

        \kappa_j = \frac{1}{b}\left(\frac{X_j^{+} - X_j}{\Delta t}\cdot\omega_j
                    - \frac{u_j}{\alpha}\right),

    with :math:`\omega_j` (from ``X``) and :math:`u_j` the values that drove the step
    ``X -> X_new``. The Robin data use :math:`\beta\kappa_j`: the caller multiplies by
    :math:`\beta`. Call it **before** vertices are inserted or removed (then carry
    :math:`\kappa` along with :func:`parametric.spacing.respace`).

    Because :math:`|\omega_j| = \cos(\pi/N)` on a regular N-gon and the step is backward
    Euler, on a circle :math:`\kappa_j = -(1/R)(1 + O(\Delta t) + O(N^{-2}))`.

    Parameters
    ----------
    X, X_new : (N, 2) array_like
        Polygon before and after :func:`front_step`.
    u : float or (N,) array_like
        The vertex pressure that drove the step.
    alpha, b, dt : float
        As for :func:`front_step`.
    beta, gamma : float, optional
        If both are given, ``b`` must equal ``beta + gamma``. When ``b == 0`` (so
        :math:`\beta = 0` and :math:`\kappa` is not used) zeros are returned.

    Returns
    -------
    (N,) ndarray
        :math:`\kappa_j` (sign: :math:`-1/R` on a circle).
    """
    X = np.asarray(X, dtype=float)
    X_new = np.asarray(X_new, dtype=float)
    if X.shape != X_new.shape:
        raise ValueError(f"X and X_new differ in shape: {X.shape} vs {X_new.shape}")
    if beta is not None and gamma is not None and not np.isclose(b, beta + gamma,
                                                                  rtol=1e-12, atol=0.0):
        raise ValueError(f"b = {b} is not beta + gamma = {beta + gamma}")
    n = len(X)
    if b == 0.0:
        return np.zeros(n)
    u = np.broadcast_to(np.asarray(u, dtype=float), (n,))
    omega = curve.vertex_normals(X)
    V = np.einsum("ij,ij->i", X_new - X, omega) / dt
    return (V - u / alpha) / b


def _benchmark(sizes=(200, 2000), repeats=200):
    """Time :func:`front_step` (Sherman–Morrison) against a sparse LU of the cyclic matrix.

    Returns a dict ``{N: (t_sherman_morrison, t_splu)}`` of seconds per step.
    """
    import time

    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    out = {}
    for n in sizes:
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        X = np.column_stack((np.cos(t), np.sin(t)))
        u = np.ones(n)
        start = time.perf_counter()
        for _ in range(repeats):
            front_step(X, u, 1.0, 1.0, 1e-3)
        t_sm = (time.perf_counter() - start) / repeats
        start = time.perf_counter()
        for _ in range(repeats):
            diag, off, L = front_matrix(X, 1.0, 1e-3)
            omega = curve.vertex_normals(X)
            rhs = (L / 1e-3)[:, None] * X + (L * u)[:, None] * omega
            idx = np.arange(n)
            A = sp.csc_matrix((np.concatenate((diag, off, off)),
                               (np.concatenate((idx, idx, (idx + 1) % n)),
                                np.concatenate((idx, (idx + 1) % n, idx)))), shape=(n, n))
            splu(A).solve(rhs)
        t_lu = (time.perf_counter() - start) / repeats
        out[n] = (t_sm, t_lu)
    return out
