r"""One time step of the front-tracking scheme (docs/design.md §6,
``equation_ParametricFEM_u_f2``, ``equation_ParametricFEM_v_f2``).

The state after every step is consistent: ``u`` is the pressure of the current polygon
and curvature data. A step is

1. :math:`X^{n+1}` from the mass-lumped Dziuk step driven by :math:`u^n` and the weighted
   vertex normals :math:`\omega^n`;
2. the curvature of the next Robin data from the step's own normal velocity
   (only when :math:`\beta > 0`),
   :math:`\beta\kappa_j = \tfrac{\beta}{b}\left(\tfrac{X_j^{n+1}-X_j^n}{\Delta t}\cdot\omega_j - u_j/\alpha\right)`;
3. vertex spacing restored (insert / remove vertices, values carried along);
4. :math:`u^{n+1}` from the cut-cell solve of :math:`\Delta u = 1` with
   :math:`\partial_\nu u + u/\alpha = Q - \beta\kappa` on the polygon.

The stepper has the interface of :class:`phasetumour.diffuse.stepper.PhaseFieldStepper`
(``dt``, ``initial_state``, ``step``, ``diagnostics``, ``snapshot``), so the time loop,
trackers and run files are shared.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from phasetumour.core.errors import SimulationError
from phasetumour.core.guard import require_finite
from phasetumour.core.model import mass_balance_rhs

from . import bulk, curve, front, spacing
from .settings import MAX_VERTICES


#: Parts of a step whose wall time :attr:`ParametricStepper.timings` accumulates: the four
#: of the bulk solve (see :class:`parametric.bulk.BulkSolution`), the Dziuk step with the
#: curvature update, and the spacing control with the self-intersection test.
TIMED = ("geometry", "assembly", "solve", "reconstruction", "front", "spacing")


#: A polygon with less area than this many bulk cells is treated as vanished: its
#: pressure is no longer resolved by the cut-cell grid.
MIN_CELLS = 4


@dataclass
class FrontState:
    """Polygon, curvature data and pressure at time ``t`` after ``step`` steps."""

    t: float
    step: int
    X: np.ndarray
    kappa: np.ndarray
    u: np.ndarray
    solution: object = field(repr=False)


class ParametricStepper:
    """Advance the front-tracking scheme by fixed steps ``dt``.

    Parameters
    ----------
    model : phasetumour.core.model.Model
    shape : phasetumour.shapes.Shape
        Initial curve; it must be one closed curve (``shape.polygon`` refuses others).
    config : parametric.settings.ParametricConfig
        dt, initial vertex count, cut-cell grid size.
    """

    def __init__(self, model, shape, config):
        self.model, self.shape, self.config = model, shape, config
        self.dt = config.dt
        self.timings = dict.fromkeys(TIMED, 0.0)
        self.last = {"pressure_iterations": 0}

    def _robin_data(self, kappa):
        return self.model.Q - self.model.beta * kappa

    def _solve(self, X, kappa, start=None):
        solution = bulk.solve(X, self.model.alpha, self._robin_data(kappa), f=1.0,
                              h=self.config.h_bulk, start=start)
        for part in TIMED[:4]:
            self.timings[part] += getattr(solution, f"{part}_seconds")
        self.last["pressure_iterations"] = getattr(solution, "iterations", 0)
        return solution

    def initial_state(self):
        """The sampled initial polygon, its exact curvature and its pressure."""
        X = self.shape.polygon(self.config.vertices)
        self.target = curve.perimeter(X) / self.config.vertices
        kappa = np.asarray(self.shape.closest_curvature(X[:, 0], X[:, 1]), dtype=float)
        solution = self._solve(X, kappa)
        return FrontState(0.0, 0, X, kappa, solution.vertex_u, solution)

    def step(self, state):
        """Advance ``state`` by one step in place (all fields or none)."""
        start = time.perf_counter()
        m = self.model
        X_new = front.front_step(state.X, state.u, m.alpha, m.b, self.dt)
        kappa = state.kappa
        if m.beta > 0:
            kappa = front.step_curvature(state.X, X_new, state.u, m.alpha, m.b, self.dt,
                                         m.beta, m.gamma)
        self.timings["front"] += time.perf_counter() - start
        require_finite(X=X_new, kappa=kappa)  # before the spacing control meets a NaN
        start = time.perf_counter()
        t = (state.step + 1) * self.dt
        # A front far faster than dt can follow (Q = 1e9) is respaced into hundreds of
        # millions of vertices: a MemoryError, where the run should stop cleanly.
        needed = curve.perimeter(X_new) / self.target
        if not needed <= MAX_VERTICES:
            raise SimulationError(
                f"the front moved too far in one step at t = {t:g}: it would need "
                f"{needed:.3g} vertices, more than {MAX_VERTICES}; reduce parametric.dt")
        X_new, (kappa,) = spacing.respace(X_new, self.target, values=(kappa,))
        crossed = curve.self_intersects(X_new)
        self.timings["spacing"] += time.perf_counter() - start
        if crossed:
            raise SimulationError(
                f"the front would cross itself at t = {t:g}; a polygon cannot follow a "
                "change of topology: use solver = \"phase-field\"")
        area = curve.area(X_new)
        if area < MIN_CELLS * self.config.h_bulk**2:
            raise SimulationError(
                f"the tissue has shrunk to area {area:.3g} at t = {t:g}, fewer than "
                f"{MIN_CELLS} cells of the bulk grid (h_bulk = {self.config.h_bulk:g})")
        solution = self._solve(X_new, kappa, start=state.solution)
        require_finite(u=solution.vertex_u)
        state.t, state.step, state.X, state.kappa = t, state.step + 1, X_new, kappa
        state.u, state.solution = solution.vertex_u, solution

    def diagnostics(self, state):
        """History row: t, area, perimeter, radius from the polygon, mass balance."""
        area, perimeter = curve.area(state.X), curve.perimeter(state.X)
        # A simple closed counter-clockwise polygon turns once: the integral of kappa
        # (kappa = -1/R on a circle) is -2 pi.
        curvature = -2.0 * np.pi
        return {"t": state.t, "area": area, "perimeter": perimeter,
                "radius": float(np.sqrt(area / np.pi)), "curvature_integral": curvature,
                "mass_rhs": mass_balance_rhs(area, perimeter, self.model, curvature),
                "vertices": float(len(state.X)),
                "pressure_iterations": float(self.last["pressure_iterations"])}

    def checkpoint(self, state):
        """What a continuation needs besides :meth:`snapshot` (arrays, attributes): the
        finite-volume values the next solve starts from, and the spacing target."""
        return {"u_fv": state.solution.u_fv}, {"target": self.target}

    def restore(self, t, step, arrays, resume_arrays, resume_attrs):
        """The state of a :meth:`snapshot` with its :meth:`checkpoint`; the bulk
        geometry is rebuilt from the polygon, as the solve made it."""
        X = np.array(arrays["X"], dtype=np.float64)
        self.target = float(resume_attrs["target"])
        solution = bulk.warm_start(X, self.config.h_bulk, resume_arrays["u_fv"])
        return FrontState(float(t), int(step), X, np.array(arrays["kappa"], dtype=np.float64),
                          np.array(arrays["u_vertices"], dtype=np.float64), solution)

    def snapshot(self, state):
        """Vertices ``X`` (N, 2), ``u_vertices``, ``kappa`` and the bulk cells."""
        s = state.solution
        return {"X": state.X, "u_vertices": state.u, "kappa": state.kappa,
                "x": s.x, "y": s.y, "h": np.full(len(s.x), s.h), "u": s.u,
                "fraction": s.fraction}
