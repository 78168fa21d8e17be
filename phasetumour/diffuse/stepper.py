r"""One time step of the phase-field scheme on an adaptive quadtree (docs/design.md §3).

The state after every step is consistent: :math:`u` is the pressure of the current
:math:`\varphi` and :math:`\tilde\kappa`. A step is

1. :math:`\varphi^{n+1}` from the Allen-Cahn VI driven by :math:`u^n`;
2. :math:`\tilde\kappa^{n+1}` from the curvature extension (only when :math:`\beta > 0`);
3. a new quadtree if the interface came close to the edge of the fine band;
4. :math:`u^{n+1}` from the pressure problem, warm-started from :math:`u^n`.
"""

import time
from dataclasses import dataclass, field, fields

import numpy as np

from ..core.errors import SimulationError
from ..core.guard import require_finite
from ..core.model import mass_balance_rhs
from ..grid.refinement import (Levels, fine_margin, grid_for_phase, grid_for_shape,
                               grid_from_cells)
from ..grid.transfer import Transfer
from .allen_cahn import AllenCahn
from .kernels import diffuse_measures, phase_checks
from .mean_curvature import mean_curvature_integral
from .phasefield import initial_phi
from .pressure import PressureSolver
from .timestep import StepControl
from .topology import EulerCount, total_curvature


@dataclass
class State:
    """Fields on the current grid at time ``t`` after ``step`` steps.

    ``kappa_tilde`` is the curvature extension :math:`\\tilde\\kappa` of ``curv_ext``
    (zero without beta), which the run file stores as ``kappa``; ``margin`` is each cell's
    distance to a coarser leaf.
    """

    t: float
    step: int
    grid: object
    phi: np.ndarray
    u: np.ndarray
    kappa_tilde: np.ndarray
    margin: np.ndarray = field(repr=False)

    def take(self, other):
        """Become ``other``, every field at once (once all of them are computed)."""
        for f in fields(self):
            setattr(self, f.name, getattr(other, f.name))


class PhaseFieldStepper:
    """Advance the phase-field model by fixed steps ``dt``, or by steps it chooses
    (``dt = "auto"``, :mod:`phasetumour.diffuse.timestep`).

    Parameters
    ----------
    model : phasetumour.core.model.Model
        Q, alpha, beta, gamma.
    shape : phasetumour.shapes.Shape
        Initial curve :math:`\\Gamma(0)`.
    config : phasetumour.diffuse.settings.PhaseFieldConfig
        epsilon, dt, box, target sizes, buffer, solver tolerances.
    """

    def __init__(self, model, shape, config):
        self.model, self.shape, self.config = model, shape, config
        self.epsilon = config.epsilon
        self.control = StepControl.for_config(config, model)
        self.dim = getattr(shape, "dim", 2)
        self.levels = Levels.from_sizes(config.box, config.h_fine, config.h_interior,
                                        config.h_coarse, self.dim)
        self.buffer = config.buffer
        # Regrid before the band is closer than this to a coarser cell.
        self.guard = 0.5 * self.buffer
        self.allen_cahn = AllenCahn(config.epsilon, model.b, model.alpha,
                                    self.control.bound if self.control.adaptive else config.dt,
                                    tol=config.ac_tol, coupling=config.coupling)
        self.pressure = PressureSolver(model.Q, model.alpha, model.beta, config.epsilon,
                                       tol=config.pressure_tol,
                                       step_tol=config.pressure_step_tol,
                                       coupling=config.coupling)
        self.timings = dict.fromkeys(("pressure_setup", "pressure_solve", "allen_cahn",
                                      "regrid"), 0.0)
        self.regrids = 0
        self._euler = EulerCount()
        self._warm_start = None
        self.last = {"pressure_iterations": 0, "pressure_residual": 0.0, "ac_sweeps": 0,
                     "ac_residual": 0.0, "dt": 0.0}

    @property
    def dt(self):
        """The size of the next step."""
        return self.control.dt

    @property
    def adaptive(self):
        """Whether the stepper chooses its steps (``dt = "auto"``)."""
        return self.control.adaptive

    def initial_state(self):
        """:math:`\\varphi^0` (``phiid``), :math:`\\tilde\\kappa^0` and the pressure."""
        start = time.perf_counter()
        half_width = np.pi * self.epsilon / 2 + self.buffer
        grid = grid_for_shape(self.levels, self.shape.signed_distance, half_width)
        phi = initial_phi(self.shape.signed_distance(*grid.centre), self.epsilon)
        if self.model.beta > 0:
            kappa = self.allen_cahn.initial_curvature(
                self.shape.closest_curvature(*grid.centre), phi)
        else:
            kappa = np.zeros(grid.n_cells)
        self.timings["regrid"] += time.perf_counter() - start
        state = State(0.0, 0, grid, phi, np.zeros(grid.n_cells), kappa,
                      fine_margin(grid, self.levels, self.guard))
        self._check(state)
        self._solve_pressure(state)
        return state

    def step(self, state, t_stop=None):
        """Advance ``state`` by one step in place (ending at ``t_stop`` if that is within
        the next step of an adaptive stepper).

        The new fields are assigned only once all of them are known, so an interrupt
        in the middle of a step leaves the previous, consistent state.
        """
        start = time.perf_counter()
        dt = self.control.size(state.t, t_stop)
        phi = self.allen_cahn.step(state.grid, state.phi, state.u, dt)
        kappa = state.kappa_tilde
        if self.model.beta > 0:
            kappa = self.allen_cahn.curvature(phi, state.phi, state.u, state.kappa_tilde, dt,
                                              forcing=self.allen_cahn.last_forcing)
        self.timings["allen_cahn"] += time.perf_counter() - start
        checks = phase_checks(phi, state.phi, state.margin, state.grid.on_boundary(),
                              self.guard, kappa)
        if not checks[4]:  # before the regrid and the pressure meet it
            require_finite(phi=phi, kappa=kappa)
        self.last["ac_sweeps"] = self.allen_cahn.last_sweeps
        self.last["ac_residual"] = self.allen_cahn.last_residual
        self.last["dt"] = dt
        if self.control.adaptive:
            t = t_stop if t_stop is not None and dt == t_stop - state.t else state.t + dt
        else:
            t = (state.step + 1) * dt
        new = State(t, state.step + 1, state.grid, phi, state.u, kappa, state.margin)
        if self.control.adaptive:
            self.control.update(checks[3], dt)
        self._refuse(new, *checks[:2])
        if checks[2]:
            self.regrid(new)
        self._solve_pressure(new)
        require_finite(u=new.u)
        state.take(new)

    def regrid(self, state):
        """Move all fields of ``state`` to a quadtree adapted to its interface."""
        start = time.perf_counter()
        grid = grid_for_phase(self.levels, state.grid, state.phi, self.buffer)
        move = Transfer(state.grid, grid)
        state.phi, state.u = move(state.phi), move(state.u)
        state.kappa_tilde = move(state.kappa_tilde)
        # The first solve on the new grid starts from the pressure before its masking:
        # the masked one is far from the solution next to the band (residual 11 times
        # that of a zero start, measured on the merging settings).
        self._warm_start = None
        if self.pressure.grid is state.grid and self.pressure.unmasked is not None:
            self._warm_start = move(self.pressure.unmasked)
        state.grid = grid
        state.margin = fine_margin(grid, self.levels, self.guard)
        self.regrids += 1
        self.timings["regrid"] += time.perf_counter() - start

    def _solve_pressure(self, state):
        if self.pressure.grid is not state.grid:
            self.pressure.set_grid(state.grid)
        start = self._warm_start if self._warm_start is not None else state.u
        self._warm_start = None
        state.u, info = self.pressure.solve(state.phi, state.kappa_tilde, start)
        self.timings["pressure_setup"] += info.setup_seconds
        self.timings["pressure_solve"] += info.solve_seconds
        self.last["pressure_iterations"] = info.iterations
        self.last["pressure_residual"] = info.residual

    def _check(self, state):
        touches, tissue, _, _, _ = phase_checks(state.phi, state.phi, state.margin,
                                                state.grid.on_boundary(), self.guard,
                                                state.kappa_tilde)
        self._refuse(state, touches, tissue)

    @staticmethod
    def _refuse(state, touches, tissue):
        """Stop at a band on the box's edge or a vanished tissue (``phase_checks``)."""
        if touches:
            raise SimulationError(f"the interface reached the edge of the box at t = {state.t:g}; "
                                  "enlarge phase_field.box")
        if not tissue:
            raise SimulationError(f"the tissue vanished at t = {state.t:g}")

    def diagnostics(self, state):
        """History row: t, area, perimeter, radius, the total curvature of the zero
        contour, the right-hand side of the mass balance, the least pressure where
        phi = 1 (``u_min``) and solver counters."""
        area, perimeter, u_min = diffuse_measures(state.phi, state.grid.area, self.epsilon,
                                                  state.u)
        if self.dim == 2:
            radius = float(np.sqrt(max(area, 0.0) / np.pi))
            curvature = total_curvature(state.grid, state.phi, self._euler)
        else:
            # in 3D: area is the volume, perimeter the surface area, radius that of the
            # sphere of equal volume; the mean-curvature integral is not topological
            radius = float(np.cbrt(3.0 * max(area, 0.0) / (4.0 * np.pi)))
            curvature = mean_curvature_integral(state.grid, state.phi, self.epsilon,
                                                perimeter)
        rhs = mass_balance_rhs(area, perimeter, self.model, curvature)
        # u_min against AllenCahn.bulk_bound: below it the paper's scheme leaves phi = 1
        # inside
        return {"t": state.t, "area": float(area), "perimeter": float(perimeter),
                "radius": radius, "curvature_integral": curvature, "mass_rhs": rhs,
                "u_min": float(u_min),
                "cells": float(state.grid.n_cells),
                "pressure_iterations": float(self.last["pressure_iterations"]),
                "pressure_residual": float(self.last["pressure_residual"]),
                "ac_sweeps": float(self.last["ac_sweeps"]),
                "ac_residual": float(self.last["ac_residual"]),
                "dt": float(self.last["dt"])}

    def checkpoint(self, state):
        """What a continuation needs besides :meth:`snapshot` to take the same steps to
        the bit (arrays, attributes): the solvers' hidden state and the step size."""
        ac_arrays, ac_attrs = self.allen_cahn.resume_data(state.grid)
        p_arrays, p_attrs = self.pressure.resume_data()
        return ({**ac_arrays, **{f"pressure_{k}": v for k, v in p_arrays.items()}},
                {**ac_attrs, **{f"pressure_{k}": v for k, v in p_attrs.items()},
                 "control_dt": self.control.dt})

    def restore(self, t, step, arrays, resume_arrays, resume_attrs):
        """The state of a :meth:`snapshot` with its :meth:`checkpoint`, the solvers
        made as they were then."""
        grid = grid_from_cells(self.levels, tuple(arrays[k] for k in "xyz"[:self.dim]),
                               arrays["h"])
        state = State(float(t), int(step), grid, np.array(arrays["phi"], dtype=np.float64),
                      np.array(arrays["u"], dtype=np.float64),
                      np.array(arrays["kappa"], dtype=np.float64), fine_margin(grid, self.levels, self.guard))
        self.allen_cahn.restore(grid, resume_arrays, resume_attrs)
        prefix = "pressure_"
        self.pressure.restore(
            grid, {k[len(prefix):]: v for k, v in resume_arrays.items() if k.startswith(prefix)},
            {k[len(prefix):]: v for k, v in resume_attrs.items() if k.startswith(prefix)},
            state.phi, state.kappa_tilde)
        self.control.dt = float(resume_attrs["control_dt"])
        return state

    def snapshot(self, state):
        """Arrays of a snapshot: cell centres (x, y and in 3D z) and sizes, phi, u and
        the curvature extension."""
        g = state.grid
        return {**dict(zip("xyz", g.centre)), "h": g.h, "phi": state.phi, "u": state.u,
                "kappa": state.kappa_tilde}
