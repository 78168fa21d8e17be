r"""The diffuse-domain Robin pressure solve (``equation_phase_FEM_u``).

.. math::
    -\nabla\cdot(\zeta(\varphi^n)\nabla u^n) + \frac{\delta(\varphi^n)}{\alpha}u^n
    = \delta(\varphi^n)(Q - \beta\tilde\kappa^n) - \zeta(\varphi^n)
    \quad\text{in } D, \qquad \partial_{\tilde\nu} u^n = 0 \text{ on } \partial D,

then :math:`u^n := 0` where :math:`\varphi^n = -1`. The SPD M-matrix is solved by CG
preconditioned with a Ruge-Stuben hierarchy, warm-started from the previous pressure.

Reuse across steps (measured on the radial case, 14k cells, rtol 1e-8): a hierarchy
left as built needs about 0.55 more CG iterations per step it ages (14 one step after
setup, 47 sixty steps later); one setup costs about as much as 13 iterations. So the
hierarchy is kept until the iterations it has cost beyond its first solve add up to
the time of one setup (the ski-rental rule, within a factor two of the best schedule).
Refreshing only the Galerkin products on a frozen interpolation every step was also
measured (4 ms a step, the count still climbing 0.16 per step) and did not pay. A
forward Gauss-Seidel pre-sweep with a backward post-sweep (still a symmetric cycle)
made a solve 37 % cheaper than symmetric sweeps for one extra iteration.
"""

import time
from dataclasses import dataclass

import numpy as np
import pyamg
import scipy.sparse as sp
from scipy.sparse.linalg import cg

from .errors import SimulationError
from .kernels import assemble_pressure


@dataclass
class PressureInfo:
    """What one solve cost: CG iterations, whether the hierarchy was rebuilt, seconds."""

    iterations: int
    rebuilt: bool
    setup_seconds: float
    solve_seconds: float


class PressureSolver:
    """Solve the pressure problem on one quadtree after another.

    The system is solved in the symmetrically Jacobi-scaled form
    :math:`(D^{-1/2} A D^{-1/2})(D^{1/2} u) = D^{-1/2} b`. Without the scaling a hierarchy
    built a few steps earlier is useless: cells just outside the interface join the
    system with tiny coefficients, and CG then stalls (measured: no convergence in 5000
    iterations one step after a rebuild, against 14 with the scaling).

    Parameters
    ----------
    Q, alpha, beta, epsilon : float
        Model and interface parameters.
    tol : float
        Relative residual at which CG stops.
    maxiter : int
        CG iterations after which the solve counts as failed.
    consistent : bool
        Weight the curvature with the consistent :math:`2\\sqrt{1-\\varphi^2}/(\\pi\\varepsilon)`
        instead of :math:`\\delta(\\varphi)` (DESIGN.md section 2).
    """

    def __init__(self, Q, alpha, beta, epsilon, tol=1e-8, maxiter=1000, consistent=False):
        self.Q, self.alpha, self.beta, self.epsilon = float(Q), float(alpha), float(beta), float(epsilon)
        self.consistent = bool(consistent)
        self.tol, self.maxiter = tol, maxiter
        self.grid = None
        self.rebuilds = 0

    def set_grid(self, grid):
        """Adopt a new grid: a fresh matrix pattern, and the hierarchy is dropped."""
        st = grid.stencil
        n = grid.n_cells
        self.grid = grid
        self.matrix = sp.csr_matrix((np.zeros(st.indices.size), st.indices, st.indptr),
                                    shape=(n, n))
        self.matrix.has_sorted_indices = True
        self.scaled = self.matrix.copy()
        self._rows = np.repeat(np.arange(n), np.diff(st.indptr))
        self.rhs = np.zeros(n)
        self._hierarchy = None

    def assemble(self, phi, kappa):
        """Fill the matrix and right-hand side in place for the current fields."""
        st, g = self.grid.stencil, self.grid
        assemble_pressure(st.indptr, st.indices, st.weight, st.diag, g.area, phi, kappa,
                          self.Q, self.alpha, self.beta, self.epsilon, self.consistent,
                          self.matrix.data, self.rhs)
        return self.matrix, self.rhs

    def _stale(self):
        return self._hierarchy is None or self._excess_seconds > self._setup_seconds

    def solve(self, phi, kappa, u0=None):
        """Pressure for ``phi`` and the curvature extension ``kappa``.

        Returns
        -------
        u : ndarray
            Cell values, zero where :math:`\\varphi = -1`.
        info : PressureInfo
        """
        start = time.perf_counter()
        A, b = self.assemble(phi, kappa)
        d = 1.0 / np.sqrt(A.data[self.grid.stencil.diag])
        self.scaled.data[:] = A.data * d[self._rows] * d[A.indices]
        rebuilt = self._stale()
        amg_seconds = 0.0
        if rebuilt:
            amg_start = time.perf_counter()
            self._setup()
            amg_seconds = time.perf_counter() - amg_start
        setup = time.perf_counter() - start
        y0 = None if u0 is None else u0 / d
        y, iterations = self._cg(self.scaled, b * d, y0)
        solve = time.perf_counter() - start - setup
        if rebuilt:
            self._baseline = iterations
            self._setup_seconds, self._excess_seconds = amg_seconds, 0.0
        elif iterations > self._baseline:
            self._excess_seconds += solve * (iterations - self._baseline) / iterations
        u = y * d
        u[phi <= -1.0] = 0.0
        return u, PressureInfo(iterations, rebuilt, setup, solve)

    def _setup(self):
        fine = self.scaled.copy()
        fine.eliminate_zeros()
        self._hierarchy = pyamg.ruge_stuben_solver(
            fine, max_coarse=50,
            presmoother=("gauss_seidel", {"sweep": "forward"}),
            postsmoother=("gauss_seidel", {"sweep": "backward"}))
        self._preconditioner = self._hierarchy.aspreconditioner(cycle="V")
        self.rebuilds += 1

    def _cg(self, A, b, x0):
        count = [0]

        def tick(_):
            count[0] += 1

        x, status = cg(A, b, x0=x0, rtol=self.tol, atol=0.0, maxiter=self.maxiter,
                       M=self._preconditioner, callback=tick)
        if status > 0:
            raise SimulationError(
                f"pressure CG did not reach rtol={self.tol} in {status} iterations")
        return x, count[0]
