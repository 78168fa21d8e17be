r"""The Allen-Cahn step: a double-obstacle variational inequality, solved exactly.

With :math:`b = \beta + \gamma`, find :math:`|\varphi^{n+1}| \le 1` such that

.. math::
    r(\varphi) = \frac{\varepsilon}{\Delta t}(\varphi - \varphi^n) - b\varepsilon\Delta_h\varphi
    - \frac{b}{\varepsilon}\varphi - \frac{\pi}{4\alpha}u^n

vanishes where :math:`|\varphi^{n+1}| < 1`, is :math:`\le 0` where :math:`\varphi^{n+1} = 1`
and :math:`\ge 0` where :math:`\varphi^{n+1} = -1` (``equation_phase_FEM_v`` with
:math:`\beta` replaced by :math:`b`). The curvature extension of ``curv_ext`` follows from
the same residual.

Two couplings of the pressure into the interface are available. ``"paper"`` uses the
forcing :math:`f = \pi u^n/(4\alpha)` above. ``"consistent"`` (docs/design.md §3.6) uses
:math:`f = \sqrt{1-(\varphi^n)^2}\,u^n/\alpha`, for which the profile
:math:`\sin(d/\varepsilon)` is an exact travelling wave of the velocity law, and the
extension becomes :math:`\tilde\kappa = \kappa\sqrt{1-\varphi^2}` on the profile.
"""

import numpy as np

from ..core.errors import SimulationError
from ..grid.colouring import in_colour_runs
from ..grid.neighbours import dilate, with_neighbours
from .couplings import coupling as get_coupling
from .kernels import (allen_cahn_inverse_diagonal, allen_cahn_start, complementarity,
                      curvature_extension, projected_sor_rows)


#: The sweeps stop once the largest change of one is below this many ``tol``; then the
#: complementarity residual, checked in every cell, decides. Measured over 40 steps
#: (sweeps a step, the residual at the check over tol): at 1, merging 7.8 and 0.10,
#: radial-a0.1-b0.1-consistent 17.9 and 0.28; at 2, 7.2 and 0.25, 16.6 and 0.57, one
#: check a step; at 3 the epsilon = 0.01 case needed a second check in a quarter of them.
SWEEP_STOP = 2.0


class TimeStepError(ValueError):
    """The time step breaks the monotonicity bound of the Allen-Cahn problem."""


def check_time_step(dt, epsilon, b):
    """Refuse ``dt >= epsilon**2 / b`` with the reason."""
    bound = epsilon**2 / b
    if not dt < bound:
        raise TimeStepError(
            f"dt = {dt:g} >= epsilon^2/b = {bound:.4g}: the Allen-Cahn problem is strictly "
            "monotone only when dt < epsilon^2/b")


class AllenCahn:
    r"""Projected SOR solver of the Allen-Cahn VI on a quadtree.

    Parameters
    ----------
    epsilon, b, alpha, dt : float
        Interface width, curvature coefficient :math:`\\beta+\\gamma`, Robin parameter and
        time step (:math:`\\Delta t < \\varepsilon^2/b`).
    omega : float or None
        Over-relaxation factor in (0, 2). ``None`` takes the optimal SOR factor
        :math:`2/(1+\sqrt{1-\rho^2})` for the swept band (:meth:`relaxation`): the
        uniform fine grid's Jacobi radius
        :math:`(4b\varepsilon/h^2)/(\varepsilon/\Delta t - b/\varepsilon + 4b\varepsilon/h^2)`
        times :math:`(1+\cos(\pi/(w+1)))/2` for a band of :math:`w` cells across.
        Measured with the unbounded grid's radius (sweeps per step, fixed u = 0): 318 with
        :math:`\omega = 1` against 65 with the optimal factor at
        :math:`\varepsilon = 0.05, b = 1, h = 0.0094`, and 15 against 12 at
        :math:`\varepsilon = 0.075, b = 0.1, h = 0.0234`; no fixed factor did better.
    tol : float
        Stop when the complementarity residual (the step a projected Jacobi sweep
        would take, in units of :math:`\varphi`) is below ``tol`` in every cell.
    """

    def __init__(self, epsilon, b, alpha, dt, omega=None, tol=1e-5, maxiter=20000,
                 coupling="paper"):
        check_time_step(dt, epsilon, b)
        self.coupling = get_coupling(coupling)
        if omega is not None and not 0.0 < omega < 2.0:
            raise ValueError(f"omega must lie in (0, 2), got {omega}")
        self.epsilon, self.b, self.alpha, self.dt = float(epsilon), float(b), float(alpha), float(dt)
        self.omega, self.tol, self.maxiter = omega, float(tol), int(maxiter)
        self.last_sweeps, self.last_residual = 0, 0.0
        self.max_rounds = 50
        self._previous = None
        self.last_forcing = None  # the forcing of the last step, for its curvature
        self._operator_of = None  # (grid, dt) of the kept reciprocal diagonal and omega
        self._work = None

    def relaxation(self, h, dt=None, dim=2):
        """The over-relaxation factor used on a grid of ``dim`` dimensions whose finest
        cells have size ``h`` (for the step ``dt``, by default the solver's)."""
        if self.omega is not None:
            return float(self.omega)
        dt = self.dt if dt is None else dt
        stiffness = 2.0 * dim * self.b * self.epsilon / h**2
        # Jacobi's spectral radius on the swept band: about pi epsilon / h cells across
        # plus a neighbour each side, held at the obstacles beyond, so the slowest mode
        # across it has (1 + cos(pi / (width + 1))) / 2 of an unbounded grid's. Measured
        # sweeps a step: 32-35 at epsilon = 0.01 against 39-44 with the unbounded
        # grid's radius (the best fixed omega, 1.6, gives 32-35), 13-14 on the merging
        # settings (14 before).
        width = np.pi * self.epsilon / h + 2.0
        rho = (stiffness / (self.epsilon / dt - self.b / self.epsilon + stiffness)
               * 0.5 * (1.0 + np.cos(np.pi / (width + 1.0))))
        return 2.0 / (1.0 + np.sqrt(1.0 - rho**2))

    @property
    def bulk_bound(self):
        r"""The lowest pressure at which :math:`\varphi = 1` stays the solution in the
        bulk of the tissue.

        At a cell whose neighbours are all 1 the residual of the VI at
        :math:`\varphi^n = \varphi^{n+1} = 1` is :math:`r = -b/\varepsilon - f`. The
        obstacle holds while :math:`r \le 0`; with the paper's forcing
        :math:`f = \pi u/(4\alpha)` that is

        .. math::
            u \ge -\frac{4\alpha b}{\pi\varepsilon},

        and below it :math:`\varphi` leaves 1 inside the tissue, far from the interface,
        and the diffuse-domain pressure with it. The consistent forcing vanishes at
        :math:`\varphi = \pm 1`, so it has no such bound (``-inf``).
        """
        return self.coupling.bulk_bound(self.alpha, self.b, self.epsilon)

    def forcing(self, u, phi_old):
        """The pressure term of the coupling (:mod:`.couplings`)."""
        return self.coupling.forcing(u, phi_old, self.alpha)

    def step(self, grid, phi_old, u, dt=None):
        r"""Solve for :math:`\varphi^{n+1}` given :math:`\varphi^n` and :math:`u^n`.

        Only the cells that can move are swept: the band :math:`|\varphi^n| < 1` and its
        neighbours. Then the complementarity residual (:func:`~phasetumour.diffuse.kernels.complementarity`)
        is computed in every cell; cells where it exceeds ``tol`` (a bulk cell the
        forcing pushes off its obstacle, a front that moved by more than a cell) join
        the swept set with their neighbours, until it is below ``tol`` everywhere. The
        result is the solution of the whole VI, found at the cost of the band. ``dt``
        is the step (by default the solver's; never above the monotonicity bound).
        """
        dt = self.dt if dt is None else float(dt)
        if dt != self.dt:
            check_time_step(dt, self.epsilon, self.b)
        phi_old = np.ascontiguousarray(phi_old, dtype=np.float64)
        forcing = self.forcing(u, phi_old)
        self.last_forcing = forcing
        n = grid.n_cells
        phi = np.empty(n)
        source, seed, swept, residual = self._work_arrays(grid)
        before, ratio = self._before(grid, dt)
        allen_cahn_start(phi_old, phi_old if before is None else before, ratio,
                         before is not None, grid.area, forcing, self.epsilon / dt, phi,
                         source, seed)
        inverse, omega = self._operator(grid, dt)
        diffusion = self.b * self.epsilon
        st = grid.stencil
        dilate(st.indptr, st.indices, seed, swept)
        sweeps = 0
        for _ in range(self.max_rounds):
            # colour by colour: red-black on the uniform band, so consecutive updates
            # never depend on each other (merging settings: 12 sweeps a step against 21
            # in Morton order)
            rows, starts = in_colour_runs(grid.by_colour, swept, grid.colour)
            done, change = projected_sor_rows(st.indptr, st.indices, st.weight, source,
                                              inverse, diffusion, omega,
                                              SWEEP_STOP * self.tol,
                                              self.maxiter - sweeps, rows, starts, phi)
            sweeps += done
            largest = complementarity(st.indptr, st.indices, st.weight, source, inverse,
                                      diffusion, phi, residual)
            if largest < self.tol:
                break
            if sweeps >= self.maxiter:
                raise SimulationError(f"projected SOR stopped at complementarity residual "
                                      f"{largest:.3g} after {sweeps} sweeps")
            outside = (residual >= self.tol) & ~swept
            if outside.any():  # else the swept cells only need more sweeps
                swept |= with_neighbours(st, outside)
        else:
            raise SimulationError(f"projected SOR: complementarity residual {largest:.3g} "
                                  f"after {self.max_rounds} extensions of the swept cells")
        self.last_sweeps, self.last_residual = sweeps, float(largest)
        self._previous = (grid, phi_old, dt)
        return phi

    def resume_data(self, grid):
        """The previous step's start field when the next step on ``grid`` extrapolates
        from it (arrays, attributes; both empty otherwise)."""
        if self._previous is None or self._previous[0] is not grid:
            return {}, {}
        return {"previous_phi": self._previous[1]}, {"previous_dt": self._previous[2]}

    def restore(self, grid, arrays, attrs):
        """Undo :meth:`resume_data` on ``grid``."""
        self._previous = None
        if "previous_phi" in arrays:
            self._previous = (grid, np.array(arrays["previous_phi"], dtype=np.float64),
                              float(attrs["previous_dt"]))

    def _work_arrays(self, grid):
        """The right-hand side, seed, swept cells and residual of a step on ``grid``,
        kept while the grid is (a step's work allocates nothing but the new phi)."""
        if self._work is None or self._work[0] is not grid:
            n = grid.n_cells
            self._work = (grid, np.empty(n), np.empty(n, dtype=np.bool_),
                          np.empty(n, dtype=np.bool_), np.empty(n))
        return self._work[1:]

    def _operator(self, grid, dt):
        """The reciprocal of the matrix diagonal and the over-relaxation factor
        (:meth:`relaxation`) on ``grid`` for the step ``dt``, kept while both are."""
        if self._operator_of is None or self._operator_of[0] is not grid \
                or self._operator_of[1] != dt:
            inverse = np.empty(grid.n_cells)
            allen_cahn_inverse_diagonal(grid.stencil.indptr, grid.stencil.weight, grid.area,
                                        self.epsilon / dt - self.b / self.epsilon,
                                        self.b * self.epsilon, inverse)
            self._operator_of = (grid, dt, inverse,
                                 self.relaxation(grid.h.min(), dt, grid.dim))
        return self._operator_of[2:]

    def _before(self, grid, dt):
        r"""What the start of the sweeps extrapolates from: :math:`\varphi^{n-1}` and
        :math:`\Delta t/\Delta t_{n-1}` when the last step ran on the same grid (the
        start :math:`\Pi_{[-1,1]}(\varphi^n + \frac{\Delta t}{\Delta t_{n-1}}
        (\varphi^n - \varphi^{n-1}))`, :func:`~.kernels.allen_cahn_start`), else
        ``None`` (the start is :math:`\varphi^n`). A front moving steadily leaves an
        error of second order in :math:`\Delta t` instead of first."""
        if self._previous is None or self._previous[0] is not grid:
            return None, 0.0
        _, before, dt_before = self._previous
        return before, dt / dt_before

    def curvature(self, phi, phi_old, u, kappa, dt=None, forcing=None):
        r"""Curvature extension (``curv_ext``) on the new interface, ``kappa`` elsewhere:

        .. math::
            \tilde\kappa^{n+1} = \frac{1}{b}\left(\frac{\varepsilon}{\Delta t}
            (\varphi^{n+1} - \varphi^n) - f\right)
            \quad\text{where } |\varphi^{n+1}| < 1,

        with :math:`f` the forcing of the step, so that :math:`b\tilde\kappa` is exactly
        the step's :math:`b(\varepsilon\Delta_h\varphi + \varphi/\varepsilon)`. ``forcing``
        is that step's (:attr:`last_forcing`, which the stepper passes) or, when omitted,
        computed again from ``u`` and ``phi_old``.
        """
        dt = self.dt if dt is None else dt
        if forcing is None:
            forcing = self.forcing(u, np.ascontiguousarray(phi_old, dtype=np.float64))
        out = np.empty(phi.size)
        curvature_extension(phi, phi_old, forcing, kappa, self.epsilon / dt, self.b, out)
        return out

    def initial_curvature(self, kappa, phi):
        """:math:`\\tilde\\kappa^0` from the curvature at the closest point of
        :math:`\\Gamma(0)`, as the coupling extends it (:mod:`.couplings`)."""
        return self.coupling.initial_curvature(kappa, phi)
