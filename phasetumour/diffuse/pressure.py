r"""The diffuse-domain Robin pressure solve (``equation_phase_FEM_u``).

.. math::
    -\nabla\cdot(\zeta(\varphi^n)\nabla u^n) + \frac{\delta(\varphi^n)}{\alpha}u^n
    = \delta(\varphi^n)(Q - \beta\tilde\kappa^n) - \zeta(\varphi^n)
    \quad\text{in } D, \qquad \partial_{\tilde\nu} u^n = 0 \text{ on } \partial D,

then :math:`u^n := 0` where :math:`\varphi^n = -1`. The SPD M-matrix is solved by CG
preconditioned with one V-cycle of the quadtree's own multigrid
(:mod:`phasetumour.diffuse.multigrid`): the interpolation is parent-to-children, fixed while the
grid is, and the coarse operators are Galerkin sums with their flux scaled, rebuilt at
the cost of about five matrix-vector products every fourth step (or sooner when CG
slows), so nothing is set up per step and no hierarchy ages. The whole CG runs in one
compiled call, and ends with the Galerkin correction of the pressure's offset over the
tissue (:math:`\varphi > -1`), the mode a few iterations leave.

Stopping rule. Each solve is warm-started from the previous step's pressure (before
the masking where :math:`\varphi = -1`), whose residual is what one step changed. A
solve on the same grid stops once that residual is reduced by ``step_tol`` (or below
``tol`` times the right-hand side): the pressure then lags the exact one of the step by
a fraction ``step_tol`` of what one first-order step of the velocity
:math:`V = u/\alpha` changes anyway. The first solve on a new grid starts from the
pressure carried over from the old one and stops at the same residual as the solves
before it: ``step_tol`` times their last warm start's (relative to the right-hand
side). A solve with nothing to go by, the first of a run (or a new grid before any
warm solve), goes to ``tol``.
Measured on radial-a0.1-b0.1-consistent (epsilon = 0.01, ac_tol = 1e-6) to t = 0.1: the
radius error is -5.54998e-4 solved to 1e-8 every step, -5.52673e-4 with 0.3 (1.97
iterations a step; without the offset's correction -5.39433e-4 in 2.06). The earlier
cycle (unscaled Galerkin products, over-corrected) gave -5.54132e-4 in 2.72 iterations
(docs/design.md §5.2).

The rule watches the residual, which is mostly the high-frequency change the step made
next to the band; a smoother cycle meets it sooner while the smooth error, the one the
velocity feels, is left. Two Gauss-Seidel sweeps on the finest level instead of one met
0.3 in 1.78 iterations instead of 2.67 (earlier cycle), and moved that radius error by
11 %; so the cycle keeps one sweep (docs/design.md §9.2).
"""

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..core.errors import SimulationError
from .couplings import coupling as get_coupling
from .kernels import assemble_pressure, masked_copy
from .multigrid import Multigrid


#: Solves between two rebuilds of the coarse operators (a solve that needs more CG
#: iterations than the first after a rebuild also triggers one). Mean CG iterations a
#: step on radial-a0.1-b0.1-consistent (t 0 to 0.05) for 1 / 2 / 4 / 8 / 16: 1.89 / 1.84 /
#: 1.87 / 2.48 / 7.77; merging (t 0.5 to 0.7) for 1 / 2 / 4: 1.09 / 1.18 / 1.22, where a
#: rebuild costs about five products, so 4.
COARSE_EVERY = 4


@dataclass
class PressureInfo:
    """What one solve cost: CG iterations, whether the grid was new, seconds, and the
    final and initial residuals relative to the right-hand side."""

    iterations: int
    rebuilt: bool
    setup_seconds: float
    solve_seconds: float
    residual: float = 0.0
    initial_residual: float = 0.0


class PressureSolver:
    """Solve the pressure problem on one quadtree after another.

    Parameters
    ----------
    Q, alpha, beta, epsilon : float
        Model and interface parameters.
    tol : float
        Relative residual (to the right-hand side) of the first solve on a grid, and the
        floor of every later one.
    step_tol : float
        Fraction of the warm start's residual a later solve on the same grid leaves.
    maxiter : int
        CG iterations after which the solve counts as failed.
    coupling : str or phasetumour.diffuse.couplings.Coupling
        Gives the weight of the curvature in the Robin data.
    """

    def __init__(self, Q, alpha, beta, epsilon, tol=1e-8, step_tol=0.3, maxiter=500,
                 coupling="paper"):
        self.Q, self.alpha, self.beta, self.epsilon = float(Q), float(alpha), float(beta), float(epsilon)
        self.coupling = get_coupling(coupling)
        self.tol, self.step_tol, self.maxiter = float(tol), float(step_tol), int(maxiter)
        self.grid = None
        self._reference = None
        self.rebuilds = 0
        self.coarse_every = COARSE_EVERY

    def set_grid(self, grid):
        """Adopt a new grid: its multigrid, whose finest level the solves assemble into."""
        start = time.perf_counter()
        n = grid.n_cells
        self.grid = grid
        self.multigrid = Multigrid(grid)
        self._rhs0 = np.zeros(n)  # in level 0's order
        self._warm = None
        self._since_coarse, self._last_iterations, self._coarse_iterations = 0, 0, 0
        # self._reference, the last warm start's relative residual, outlives the grid
        self.rebuilds += 1
        self._grid_seconds = time.perf_counter() - start

    def resume_data(self):
        """What the next solve depends on besides the fields (arrays, attributes): the
        warm start, the fields the lagged coarse operators were built from and the
        counters of the rebuild rule."""
        arrays = {"warm": self._warm}
        if self._since_coarse:  # else they are the fields of the last solve, the state's
            arrays["coarse_phi"], arrays["coarse_kappa"] = self._coarse_fields
        attrs = {"since_coarse": self._since_coarse,
                 "last_iterations": self._last_iterations,
                 "coarse_iterations": self._coarse_iterations}
        if self._reference is not None:
            attrs["reference"] = self._reference
        return arrays, attrs

    def restore(self, grid, arrays, attrs, phi, kappa):
        """Become the solver that wrote :meth:`resume_data` on ``grid`` after solving
        for ``phi`` and ``kappa``: the coarse operators are rebuilt from the fields they
        were built from, so the next solve is the same to the bit."""
        self.set_grid(grid)
        fields = (arrays["coarse_phi"], arrays["coarse_kappa"]) if "coarse_phi" in arrays \
            else (phi, kappa)
        self._assemble_level0(*fields)
        self.multigrid.refresh_coarse(True)
        self._coarse_fields = fields
        self._warm = np.array(arrays["warm"], dtype=np.float64)
        self._since_coarse = int(attrs["since_coarse"])
        self._last_iterations = int(attrs["last_iterations"])
        self._coarse_iterations = int(attrs["coarse_iterations"])
        self._reference = float(attrs["reference"]) if "reference" in attrs else None

    @property
    def unmasked(self):
        r"""The last solution before the masking where :math:`\varphi = -1` (``None``
        before the first solve on this grid): the warm start to carry to a new grid."""
        return self._warm

    def _assemble_into(self, phi, kappa, row, entry, data, rhs, active, inverse):
        st, g = self.grid.stencil, self.grid
        w = self.coupling.curvature_weight(phi, self.epsilon)
        assemble_pressure(st.indptr, st.indices, st.weight, st.diag, g.area, phi, kappa, w,
                          self.Q, self.alpha, self.beta, self.epsilon, row, entry, data,
                          rhs, active, inverse)

    def _assemble_level0(self, phi, kappa):
        # straight into the multigrid's finest level, in its order
        h = self.multigrid.hierarchy
        data, active, inverse = self.multigrid.level0()
        self._assemble_into(phi, kappa, h.level0_row, h.level0_entry, data, self._rhs0,
                            active, inverse)

    def assemble(self, phi, kappa):
        """The matrix (CSR in the grid's order) and right-hand side for the current
        fields: what :meth:`solve` writes into the multigrid's finest level."""
        st = self.grid.stencil
        n, nnz = self.grid.n_cells, st.indices.size
        data, rhs = np.zeros(nnz), np.zeros(n)
        self._assemble_into(phi, kappa, np.arange(n), np.arange(nnz), data, rhs,
                            np.empty(n, dtype=np.int8), np.empty(n))
        matrix = sp.csr_matrix((data, st.indices, st.indptr), shape=(n, n))
        matrix.has_sorted_indices = True
        return matrix, rhs

    @property
    def matrix(self):
        """The matrix of the last assembly into the multigrid's finest level, CSR in the
        grid's order (a copy; ``bench`` times its products; all zeros before the first
        assembly on a grid)."""
        st, h = self.grid.stencil, self.multigrid.hierarchy
        data = np.empty(st.indices.size)
        data[h.entry_permutation] = self.multigrid.level0()[0]
        matrix = sp.csr_matrix((data, st.indices, st.indptr), shape=(self.grid.n_cells,) * 2)
        matrix.has_sorted_indices = True
        return matrix

    def solve(self, phi, kappa, u0=None):
        """Pressure for ``phi`` and the curvature extension ``kappa``.

        ``u0`` is the warm start on a new grid; on the grid of the last solve that
        solve's own unmasked pressure is used.

        Returns
        -------
        u : ndarray
            Cell values, zero where :math:`\\varphi = -1`.
        info : PressureInfo
        """
        start = time.perf_counter()
        fresh = self._warm is None
        setup = self._grid_seconds if fresh else 0.0
        self._assemble_level0(phi, kappa)
        # the coarse operators are rebuilt on a new grid, every COARSE_EVERY solves and
        # as soon as a solve needs more iterations than the first after the last rebuild
        coarse = (fresh or self._since_coarse + 1 >= self.coarse_every
                  or self._last_iterations > self._coarse_iterations)
        self.multigrid.refresh_coarse(coarse)
        self._since_coarse = 0 if coarse else self._since_coarse + 1
        setup += time.perf_counter() - start
        n = self.grid.n_cells
        if not fresh:
            u = self._warm.copy()
        elif u0 is None:
            u = np.zeros(n)
        else:
            u = np.array(u0, dtype=np.float64)
            if u.shape != (n,):
                raise ValueError(f"warm start of shape {u.shape} on a grid of {n} cells")
        if not fresh:
            tol, step_tol = self.tol, self.step_tol
        elif u0 is not None and self._reference is not None:
            # carried over from the last grid: the residual its solves stopped at.
            # Measured with the earlier cycle, CG iterations of a solve after a
            # regrid to tol / to this:
            # radial-a0.1-b0.1-consistent 18.9 / 5.4 (radius error at t = 0.5 moved by
            # 1e-8 of the radius), merging 16.8 / 5.1 (area at t = 5 by 9e-8).
            tol, step_tol = max(self.tol, self.step_tol * self._reference), 0.0
        else:
            tol, step_tol = self.tol, 0.0
        iterations, residual, initial = self.multigrid.cg(self._rhs0, u, tol, step_tol,
                                                          self.maxiter, phi > -1.0,
                                                          level0_rhs=True)
        target = max(tol, step_tol * initial)
        if not fresh:
            self._reference = initial
        if not residual <= target:
            raise SimulationError(
                f"pressure CG did not reach its relative residual {target:.3g} in "
                f"{iterations} iterations (residual {residual:.3g})")
        self._warm = u
        self._last_iterations = iterations
        if coarse:
            self._coarse_fields = (phi, kappa)
            # the reference is a warm solve's count: a fresh grid's first solve goes to
            # tol and takes several times as many
            self._coarse_iterations = self.maxiter if fresh else iterations
        solve = time.perf_counter() - start - setup
        masked = np.empty(n)
        masked_copy(u, phi, masked)
        return masked, PressureInfo(iterations, fresh, setup, solve, residual, initial)
