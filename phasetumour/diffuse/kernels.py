r"""Compiled kernels on raw arrays (CSR stencil of a quadtree, cell values).

Each kernel has a readable reference in :mod:`phasetumour.diffuse.operators`; the tests check
the two agree. Kernels work in place and take no Python objects, so numba caches them.
"""

import numpy as np
from numba import prange

from ..core.jit import jit, unsigned
from ..core.parallel import BLOCK, PARALLEL_MIN, n_blocks, twin


def _assemble_pressure(indptr, indices, weight, diag, area, phi, kappa, w, Q, alpha, beta,
                       epsilon, row, entry, data, rhs, active, inverse):
    # grid cell i's equation goes to row[i], its stored entry k to entry[k]
    n = indptr.size - 1
    c_delta = 2.0 / (np.pi * epsilon)
    for i in prange(n):
        zi = 0.5 * (1.0 + phi[i])
        total = 0.0
        flag = 0
        for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
            j = indices[k]
            if j == i:
                continue
            c = 0.5 * (zi + 0.5 * (1.0 + phi[unsigned(j)])) * weight[k]
            data[unsigned(entry[k])] = -c
            total += c
            if c != 0.0:
                flag = 1
        d = c_delta * (1.0 - phi[i] * phi[i])
        total += area[i] * d / alpha
        r = unsigned(row[i])
        if total > 0.0:
            rhs[r] = area[i] * (d * Q - beta * w[i] * kappa[i] - zi)
        else:
            total = 1.0
            rhs[r] = 0.0
        data[unsigned(entry[diag[i]])] = total
        active[r] = flag
        inverse[r] = 1.0 / total


_assemble_serial, _assemble_parallel = twin(_assemble_pressure)


@jit
def assemble_pressure(indptr, indices, weight, diag, area, phi, kappa, w, Q, alpha, beta,
                      epsilon, row, entry, data, rhs, active, inverse):
    r"""Fill the diffuse-domain Robin matrix and right-hand side (``equation_phase_FEM_u``).

    Row :math:`i` of the finite-volume form of
    :math:`-\nabla\cdot(\zeta\nabla u) + \delta u/\alpha = \delta Q - \beta w\tilde\kappa - \zeta`:

    .. math::
        \sum_f \zeta_f \frac{\ell_f}{d_f}(u_i - u_j) + |C_i|\frac{\delta_i}{\alpha} u_i
        = |C_i|\left(\delta_i Q - \beta w_i\tilde\kappa_i - \zeta_i\right),

    with :math:`\zeta_f` the mean of the two cells and the curvature weight ``w`` given
    per cell by the coupling (:mod:`phasetumour.diffuse.couplings`). A row that is
    identically zero (the cell and all its neighbours have :math:`\varphi = -1`)
    becomes the identity with a zero right-hand side, so the pattern never changes and
    the matrix stays SPD.

    The equation of grid cell ``i`` is stored as row ``row[i]``, its stencil entry ``k``
    as ``data[entry[k]]`` (the identity maps give the grid's own CSR order; the
    multigrid's level-0 maps, :class:`~phasetumour.diffuse.multigrid.TreeHierarchy`,
    fill its finest level without a second pass). Per row, ``active`` is 1 where an
    off-diagonal entry is non-zero (the rows the multigrid solves) and ``inverse`` is
    the reciprocal diagonal. The rows are filled on all threads when there are
    ``PARALLEL_MIN`` of them.
    """
    args = (indptr, indices, weight, diag, area, phi, kappa, w, Q, alpha, beta, epsilon,
            row, entry, data, rhs, active, inverse)
    if indptr.size - 1 >= PARALLEL_MIN:
        _assemble_parallel(*args)
    else:
        _assemble_serial(*args)


@jit
def allen_cahn_start(phi_old, before, ratio, extrapolate, area, forcing, rate, phi, source,
                     seed):
    r"""What the sweeps of a step start from, in one pass: ``phi``, the guess
    :math:`\Pi_{[-1,1]}(\varphi^n + \text{ratio}\,(\varphi^n - \varphi^{n-1}))` with
    ``extrapolate`` (``before`` holds :math:`\varphi^{n-1}`), else :math:`\varphi^n`;
    ``source``, the right-hand side :math:`|C|(\text{rate}\,\varphi^n + f)` of
    :func:`projected_sor_rows` (rate :math:`= \varepsilon/\Delta t`); and ``seed``,
    the cells that can move: the band :math:`|\varphi^n| < 1` and wherever the guess
    differs from :math:`\varphi^n` (reference:
    :func:`phasetumour.diffuse.operators.allen_cahn_start`)."""
    for i in range(phi_old.size):
        old = phi_old[i]
        g = old
        if extrapolate:
            g = min(max(old + ratio * (old - before[i]), -1.0), 1.0)
        phi[i] = g
        source[i] = area[i] * (rate * old + forcing[i])
        seed[i] = abs(old) < 1.0 or g != old


@jit
def phase_checks(phi, phi_old, margin, boundary, guard, kappa):
    r"""What a step checks of its new :math:`\varphi` (and :math:`\tilde\kappa`), in one
    pass: whether the band :math:`|\varphi| < 1` touches a cell on the ``boundary`` of
    the box, whether any tissue (:math:`\varphi > -1`) is left, whether the band comes
    closer than ``guard`` to a coarser cell (``margin``, the regrid's test), the largest
    change from ``phi_old`` (the automatic step's measure), and whether ``phi`` and
    ``kappa`` are finite (the others mean nothing where they are not)."""
    touches = False
    tissue = False
    near = False
    finite = True
    change = 0.0
    for i in range(phi.size):
        p = phi[i]
        if abs(p) < 1.0:
            touches = touches or boundary[i]
            near = near or margin[i] < guard
        tissue = tissue or p > -1.0
        change = max(change, abs(p - phi_old[i]))
        finite = finite and np.isfinite(p) and np.isfinite(kappa[i])
    return touches, tissue, near, change, finite


@jit
def masked_copy(u, phi, out):
    r"""``out``: ``u``, zero where :math:`\varphi \le -1` (the pressure outside the
    tissue)."""
    for i in range(u.size):
        out[i] = 0.0 if phi[i] <= -1.0 else u[i]


@jit
def allen_cahn_inverse_diagonal(indptr, weight, area, mass, diffusion, out):
    r"""Reciprocal of the diagonal :math:`a_{ii} = |C_i|\,m + b\varepsilon\sum_f \ell_f/d_f` of
    the Allen-Cahn matrix of :func:`projected_sor_rows`, with
    :math:`m = \varepsilon/\Delta t - b/\varepsilon`."""
    for i in range(indptr.size - 1):
        total = area[i] * mass
        for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
            total += diffusion * weight[k]
        out[i] = 1.0 / total


def _relax_rows(indptr, indices, weight, source, inverse, diffusion, omega, rows, start,
                stop, phi, partial):
    # one colour's rows, rows[start:stop], block by block; each block's largest change
    for blk in prange(partial.size):
        change = 0.0
        for r in range(unsigned(start + blk * BLOCK), unsigned(min(stop, start + (blk + 1) * BLOCK))):
            i = unsigned(rows[r])
            s = source[i]
            for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                s += diffusion * weight[k] * phi[unsigned(indices[k])]
            old = phi[i]
            new = old + omega * (s * inverse[i] - old)
            new = min(1.0, max(-1.0, new))
            change = max(change, abs(new - old))
            phi[i] = new
        partial[blk] = change


def _complementarity(indptr, indices, weight, source, inverse, diffusion, phi, residual,
                     partial):
    n = indptr.size - 1
    for blk in prange(partial.size):
        largest = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            s = source[i]
            for k in range(unsigned(indptr[i]), unsigned(indptr[i + 1])):
                s += diffusion * weight[k] * phi[unsigned(indices[k])]
            rho = abs(min(1.0, max(-1.0, s * inverse[i])) - phi[i])
            residual[i] = rho
            largest = max(largest, rho)
        partial[blk] = largest


_relax_rows_serial, _relax_rows_parallel = twin(_relax_rows)
_complementarity_serial, _complementarity_parallel = twin(_complementarity)


@jit
def projected_sor_rows(indptr, indices, weight, source, inverse, diffusion, omega, tol,
                       maxiter, rows, starts, phi):
    r"""Projected SOR for the double-obstacle Allen-Cahn VI (``equation_phase_FEM_v``).

    Solves, with :math:`K` the finite-volume stiffness (:math:`-|C|\Delta_h`),

    .. math::
        \left(\tfrac{\varepsilon}{\Delta t} - \tfrac{b}{\varepsilon}\right)|C|\varphi
        + b\varepsilon K\varphi = |C|\left(\tfrac{\varepsilon}{\Delta t}\varphi^n + f\right)
        \quad\text{subject to } |\varphi| \le 1,

    in the complementarity sense, sweeping only the cells ``rows`` in their order (the
    others held fixed), ``phi`` (the initial guess) updated in place. ``rows`` holds the
    cells colour by colour, colour ``c`` from ``starts[c]`` to ``starts[c + 1]``
    (:func:`phasetumour.grid.colouring.in_colour_runs`): the cells of a colour do not
    depend on each other, so a colour of :data:`~phasetumour.core.parallel.PARALLEL_MIN`
    cells or more is swept on all threads, with the same result. ``source`` is the
    right-hand side, ``inverse`` the reciprocal of the matrix diagonal
    (:func:`allen_cahn_inverse_diagonal`) and
    ``diffusion`` :math:`= b\varepsilon`; the stencil weights vanish on the diagonal, so a
    row is one branch-free sum. The matrix is an SPD M-matrix iff
    :math:`\Delta t < \varepsilon^2/b`, and PSOR then converges for :math:`0 < \omega < 2`.
    Returns the number of sweeps and the last sweep's largest change.
    """
    change = 0.0
    sweeps = 0
    for sweep in range(maxiter):
        change = 0.0
        for c in range(starts.size - 1):
            start, stop = starts[c], starts[c + 1]
            partial = np.empty(n_blocks(stop - start))
            if stop - start >= PARALLEL_MIN:
                _relax_rows_parallel(indptr, indices, weight, source, inverse, diffusion,
                                     omega, rows, start, stop, phi, partial)
            else:
                _relax_rows_serial(indptr, indices, weight, source, inverse, diffusion,
                                   omega, rows, start, stop, phi, partial)
            for blk in range(partial.size):
                change = max(change, partial[blk])
        sweeps = sweep + 1
        if change < tol:
            break
    return sweeps, change


@jit
def complementarity(indptr, indices, weight, source, inverse, diffusion, phi, residual):
    r"""Natural residual of the Allen-Cahn VI in every cell, in units of :math:`\varphi`:

    .. math::
        \rho_i = \left|\varphi_i - \Pi_{[-1,1]}\!\left(\varphi_i - r_i/a_{ii}\right)\right|,

    zero exactly where the complementarity conditions hold (``r = 0`` on the free set,
    ``r <= 0`` at 1, ``r >= 0`` at -1), with :math:`r` the residual of
    :func:`projected_sor_rows`'s system and :math:`a_{ii}` its diagonal (``inverse``
    holds :math:`1/a_{ii}`). Fills
    ``residual`` and returns its largest value.
    """
    n = indptr.size - 1
    partial = np.empty(n_blocks(n))
    if n >= PARALLEL_MIN:
        _complementarity_parallel(indptr, indices, weight, source, inverse, diffusion, phi,
                                  residual, partial)
    else:
        _complementarity_serial(indptr, indices, weight, source, inverse, diffusion, phi,
                                residual, partial)
    largest = 0.0
    for blk in range(partial.size):
        largest = max(largest, partial[blk])
    return largest


@jit
def curvature_extension(phi, phi_old, forcing, kappa, rate, b, out):
    r"""``out``: :math:`(\mathrm{rate}(\varphi - \varphi^n) - f)/b` where
    :math:`|\varphi| < 1`, ``kappa`` elsewhere (reference:
    :func:`phasetumour.diffuse.operators.curvature_extension`)."""
    for i in range(phi.size):
        if abs(phi[i]) < 1.0:
            out[i] = (rate * (phi[i] - phi_old[i]) - forcing[i]) / b
        else:
            out[i] = kappa[i]


@jit
def diffuse_measures(phi, area, epsilon, u):
    r"""One pass of :func:`phasetumour.diffuse.phasefield.measures` and the least pressure in the
    bulk: :math:`\int\zeta(\varphi)`, :math:`\int\delta(\varphi)` and
    :math:`\min\{u_i : \varphi_i \ge 1\}` (NaN if no cell has :math:`\varphi = 1`)."""
    omega = 0.0
    gamma = 0.0
    u_min = np.inf
    c_delta = 2.0 / (np.pi * epsilon)
    for i in range(phi.size):
        omega += 0.5 * (1.0 + phi[i]) * area[i]
        gamma += c_delta * (1.0 - phi[i] * phi[i]) * area[i]
        if phi[i] >= 1.0 and u[i] < u_min:
            u_min = u[i]
    return omega, gamma, u_min if u_min < np.inf else np.nan
