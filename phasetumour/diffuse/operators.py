r"""Readable numpy/scipy references of the discrete operators.

These build the same matrices as :mod:`phasetumour.diffuse.kernels` from the face list with
scipy.sparse; they are used by the tests and by diagnostics, not in the time loop.
"""

import numpy as np
import scipy.sparse as sp

from .phasefield import delta, zeta


def stiffness(grid, coefficient=None):
    r"""Finite-volume stiffness :math:`(K u)_i = \sum_f c_f \frac{\ell_f}{d_f}(u_i - u_j)`.

    ``coefficient`` gives per-cell values whose face mean is :math:`c_f` (1 if omitted).
    """
    f = grid.faces
    w = f.transmissibility
    if coefficient is not None:
        w = w * 0.5 * (coefficient[f.a] + coefficient[f.b])
    n = grid.n_cells
    off = sp.coo_matrix((np.concatenate([-w, -w]),
                         (np.concatenate([f.a, f.b]), np.concatenate([f.b, f.a]))),
                        shape=(n, n)).tocsr()
    return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()


def pressure_system(grid, phi, kappa, w, Q, alpha, beta, epsilon):
    """Matrix and right-hand side of the pressure problem, with the curvature weight
    ``w`` per cell (reference of :func:`phasetumour.diffuse.kernels.assemble_pressure`)."""
    d = delta(phi, epsilon)
    z = zeta(phi)
    A = stiffness(grid, z) + sp.diags(grid.area * d / alpha)
    rhs = grid.area * (d * Q - beta * w * kappa - z)
    empty = A.diagonal() <= 0.0
    A = A.tolil()
    A[np.flatnonzero(empty), np.flatnonzero(empty)] = 1.0
    rhs[empty] = 0.0
    return A.tocsr(), rhs


def allen_cahn_residual(grid, phi, phi_old, forcing, epsilon, b, dt):
    r"""Pointwise residual of ``equation_phase_FEM_v``:

    .. math::
        r = \frac{\varepsilon}{\Delta t}(\varphi - \varphi^n) - b\varepsilon\Delta_h\varphi
            - \frac{b}{\varepsilon}\varphi - f.

    The VI holds when :math:`r = 0` on :math:`|\varphi|<1`, :math:`r \le 0` on
    :math:`\varphi = 1` and :math:`r \ge 0` on :math:`\varphi = -1`.
    """
    lap = stiffness(grid) @ phi / grid.area
    return (epsilon / dt * (phi - phi_old) + b * epsilon * lap - b / epsilon * phi - forcing)


def allen_cahn_start(phi_old, before, ratio, area, forcing, rate):
    """The guess, right-hand side and seed of the swept cells of an Allen-Cahn step
    (reference of :func:`phasetumour.diffuse.kernels.allen_cahn_start`; ``before`` is
    ``None`` when there is nothing to extrapolate from)."""
    phi = phi_old.copy() if before is None else np.clip(
        phi_old + ratio * (phi_old - before), -1.0, 1.0)
    return phi, area * (rate * phi_old + forcing), (np.abs(phi_old) < 1.0) | (phi != phi_old)


def projected_jacobi(grid, phi_old, forcing, epsilon, b, dt, tol=1e-12, maxiter=100000):
    """Damped projected Jacobi: a slow, obviously correct solver of the same VI."""
    K = stiffness(grid)
    mass = grid.area * (epsilon / dt - b / epsilon)
    diag = mass + b * epsilon * K.diagonal()
    rhs = grid.area * (epsilon / dt * phi_old + forcing)
    phi = phi_old.copy()
    for _ in range(maxiter):
        r = mass * phi + b * epsilon * (K @ phi) - rhs
        new = np.clip(phi - 0.8 * r / diag, -1.0, 1.0)
        if np.abs(new - phi).max() < tol:
            return new
        phi = new
    raise RuntimeError("projected Jacobi did not converge")


def curvature_extension(phi, phi_old, forcing, kappa, epsilon, dt, b):
    r""":math:`\tilde\kappa^{n+1} = (\frac{\varepsilon}{\Delta t}(\varphi^{n+1} -
    \varphi^n) - f)/b` on the band :math:`|\varphi^{n+1}| < 1`, ``kappa`` elsewhere."""
    band = np.abs(phi) < 1.0
    out = kappa.copy()
    out[band] = (epsilon / dt * (phi[band] - phi_old[band]) - forcing[band]) / b
    return out
