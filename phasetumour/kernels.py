r"""Compiled kernels on raw arrays (CSR stencil of a quadtree, cell values).

Each kernel has a readable reference in :mod:`phasetumour.operators`; the tests check
the two agree. Kernels work in place and take no Python objects, so numba caches them.
"""

import numpy as np

from .jit import jit


@jit
def assemble_pressure(indptr, indices, weight, diag, area, phi, kappa, Q, alpha, beta,
                      epsilon, consistent, data, rhs):
    r"""Fill the diffuse-domain Robin matrix and right-hand side (``equation_phase_FEM_u``).

    Row :math:`i` of the finite-volume form of
    :math:`-\nabla\cdot(\zeta\nabla u) + \delta u/\alpha = \delta Q - \beta w\tilde\kappa - \zeta`:

    .. math::
        \sum_f \zeta_f \frac{\ell_f}{d_f}(u_i - u_j) + |C_i|\frac{\delta_i}{\alpha} u_i
        = |C_i|\left(\delta_i Q - \beta w_i\tilde\kappa_i - \zeta_i\right),

    with :math:`\zeta_f` the mean of the two cells and the curvature weight
    :math:`w = \delta(\varphi)` (the paper) or, if ``consistent``,
    :math:`w = \frac{2}{\pi\varepsilon}\sqrt{1-\varphi^2}`, which integrates the
    extension :math:`\tilde\kappa = \kappa\sqrt{1-\varphi^2}` to exactly :math:`\kappa`. A row that is identically zero (the
    cell and all its neighbours have :math:`\varphi = -1`) becomes the identity with a
    zero right-hand side, so the pattern never changes and the matrix stays SPD.
    """
    n = indptr.size - 1
    c_delta = 2.0 / (np.pi * epsilon)
    for i in range(n):
        zi = 0.5 * (1.0 + phi[i])
        total = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            if j == i:
                continue
            c = 0.5 * (zi + 0.5 * (1.0 + phi[j])) * weight[k]
            data[k] = -c
            total += c
        d = c_delta * (1.0 - phi[i] * phi[i])
        w = c_delta * np.sqrt(max(1.0 - phi[i] * phi[i], 0.0)) if consistent else d
        total += area[i] * d / alpha
        if total > 0.0:
            data[diag[i]] = total
            rhs[i] = area[i] * (d * Q - beta * w * kappa[i] - zi)
        else:
            data[diag[i]] = 1.0
            rhs[i] = 0.0


@jit
def projected_sor_rows(indptr, indices, weight, area, phi_old, forcing, epsilon, b, dt,
                       omega, tol, maxiter, rows, phi):
    r"""Projected SOR for the double-obstacle Allen-Cahn VI (``equation_phase_FEM_v``).

    Solves, with :math:`K` the finite-volume stiffness (:math:`-|C|\Delta_h`),

    .. math::
        \left(\tfrac{\varepsilon}{\Delta t} - \tfrac{b}{\varepsilon}\right)|C|\varphi
        + b\varepsilon K\varphi = |C|\left(\tfrac{\varepsilon}{\Delta t}\varphi^n + f\right)
        \quad\text{subject to } |\varphi| \le 1,

    in the complementarity sense, sweeping only the cells ``rows`` (the others held
    fixed), ``phi`` (the initial guess) updated in place. The
    matrix is an SPD M-matrix iff :math:`\Delta t < \varepsilon^2/b`, and PSOR then
    converges for :math:`0 < \omega < 2`. Returns the number of sweeps and the last
    sweep's largest change.
    """
    mass = epsilon / dt - b / epsilon
    diffusion = b * epsilon
    change = 0.0
    sweeps = 0
    for sweep in range(maxiter):
        change = 0.0
        for r in range(rows.size):
            i = rows[r]
            a_ii = area[i] * mass
            s = area[i] * (epsilon / dt * phi_old[i] + forcing[i])
            for k in range(indptr[i], indptr[i + 1]):
                w = weight[k]
                if w != 0.0:
                    a_ii += diffusion * w
                    s += diffusion * w * phi[indices[k]]
            new = phi[i] + omega * (s / a_ii - phi[i])
            if new > 1.0:
                new = 1.0
            elif new < -1.0:
                new = -1.0
            delta = abs(new - phi[i])
            if delta > change:
                change = delta
            phi[i] = new
        sweeps = sweep + 1
        if change < tol:
            break
    return sweeps, change


@jit
def complementarity(indptr, indices, weight, area, phi_old, forcing, epsilon, b, dt, phi,
                    residual):
    r"""Natural residual of the Allen-Cahn VI in every cell, in units of :math:`\varphi`:

    .. math::
        \rho_i = \left|\varphi_i - \Pi_{[-1,1]}\!\left(\varphi_i - r_i/a_{ii}\right)\right|,

    zero exactly where the complementarity conditions hold (``r = 0`` on the free set,
    ``r <= 0`` at 1, ``r >= 0`` at -1), with :math:`r` the residual of
    :func:`projected_sor_rows`'s system and :math:`a_{ii}` its diagonal. Fills ``residual``
    and returns its largest value.
    """
    mass = epsilon / dt - b / epsilon
    diffusion = b * epsilon
    largest = 0.0
    for i in range(indptr.size - 1):
        a_ii = area[i] * mass
        s = area[i] * (epsilon / dt * phi_old[i] + forcing[i])
        for k in range(indptr[i], indptr[i + 1]):
            w = weight[k]
            if w != 0.0:
                a_ii += diffusion * w
                s += diffusion * w * phi[indices[k]]
        target = s / a_ii
        if target > 1.0:
            target = 1.0
        elif target < -1.0:
            target = -1.0
        rho = abs(target - phi[i])
        residual[i] = rho
        if rho > largest:
            largest = rho
    return largest
