r"""One time step of the front-tracking scheme in 3D: a triangulated front and the 3D
cut-cell pressure (docs/design.md §6.8, §6.9, §6.10).

The state after every step is consistent, as in 2D (:mod:`parametric.simulation`):
``u`` is the pressure of the current surface and curvature data. A step is

1. :meth:`parametric.surface_evolve.SurfaceFront.advance` driven by the vertex pressure
   :math:`u^n`: the step ``equation_ParametricFEM_v_f2`` with :math:`b = \beta + \gamma`,
   the self-intersection checks, the curvature data of the step's own normal velocity,
   remeshing to a target edge length that follows the area;
2. :math:`u^{n+1}` from :func:`parametric.bulk3d.solve` of :math:`\Delta u = 1` with
   :math:`\partial_\nu u + u/\alpha = Q - \beta\kappa` on the new surface.

bulk3d's CG starts from zero (it offers no warm start), so a resumed run is bit-identical
without storing the finite-volume unknowns: :meth:`SurfaceStepper.restore` solves the
stored surface again, with the same data, and gets the same ``u``.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from phasetumour.core.errors import SimulationError
from phasetumour.core.guard import require_finite
from phasetumour.core.model import mass_balance_rhs
from phasetumour.shapes import Ellipsoid

from . import bulk3d
from .settings import surface_level
from .surface_evolve import SurfaceFront
from .surface import volume
from .surface_shapes import ellipsoid, icosphere

SCALE_TO_VOLUME = True

#: Parts of a step whose wall time :attr:`SurfaceStepper.timings` accumulates: the five of
#: the bulk solve (:class:`parametric.bulk3d.BulkSolution3D`) and the front's step with its
#: checks and remeshing.
TIMED = ("geometry", "assembly", "setup", "solve", "reconstruction", "front")

#: A body with less volume than this many bulk cells is treated as vanished: its
#: pressure is no longer resolved by the cut-cell grid (the 2D rule, in volume).
MIN_CELLS = 4

#: The history's remeshing columns, each from the first row on (the front's counters
#: appear at the first remeshing): per operation its count and the volume it changed.
COUNTERS = ("flux",) + tuple(f"{prefix}{op}" for op in ("collapse", "split", "flip", "smooth")
                             for prefix in ("", "dV_"))

#: The attributes of :class:`SurfaceFront` a continuation needs besides X, F, kappa: the
#: remeshing target follows the area relative to the initial one.
_FRONT_ATTRIBUTES = ("h0", "area0", "volume0")


@dataclass
class SurfaceState:
    """Surface ``X``, ``F``, curvature data and vertex pressure at ``t`` after ``step``
    steps; the front itself lives in the stepper (:attr:`SurfaceStepper.front`)."""

    t: float
    step: int
    X: np.ndarray
    F: np.ndarray
    kappa: np.ndarray
    u: np.ndarray
    solution: object = field(repr=False)


def initial_surface(shape, vertices):
    """The triangulated :math:`\\Gamma(0)` of a sphere or an ellipsoid, from the
    icosphere of the level nearest to ``vertices`` (:func:`parametric.settings.surface_level`).

    Raises
    ------
    ValueError
        For any other shape (a union of spheres is not one closed surface).
    """
    level = surface_level(vertices)
    if not isinstance(shape, Ellipsoid):  # a Sphere is one
        raise ValueError("initial.shape: the 3D parametric solver starts from one closed "
                         "surface (sphere or ellipsoid); use solver = \"phase-field\"")
    axes = shape.semi_axes
    if len(set(axes)) == 1:
        X, F = icosphere(level, axes[0])
    else:
        X, F = ellipsoid(level, axes)
    if SCALE_TO_VOLUME:
        # vertices on the surface enclose too little (0.9 % at level 3): scaled about
        # the centre to the body's exact volume, the history's volume starts exact
        X *= (shape.volume() / volume(X, F)) ** (1.0 / 3.0)
    return X + np.asarray(shape.center, dtype=float), F


class SurfaceStepper:
    """Advance the 3D front-tracking scheme by fixed steps ``dt``.

    Parameters
    ----------
    model : phasetumour.core.model.Model
    shape : phasetumour.shapes.Sphere or phasetumour.shapes.Ellipsoid
        The initial body.
    config : parametric.settings.ParametricConfig
        dt, initial vertex count (the icosphere level nearest to it), bulk cell size.
    """

    def __init__(self, model, shape, config):
        self.model, self.shape, self.config = model, shape, config
        self.dt = config.dt
        self.timings = dict.fromkeys(TIMED, 0.0)
        self.last = {"pressure_iterations": 0}
        self.front = None

    def _front(self, X, F):
        m = self.model
        return SurfaceFront(X, F, m.alpha, m.beta + m.gamma, self.dt)

    def _solve(self, X, F, kappa):
        solution = bulk3d.solve(X, F, self.model.alpha, self.model.Q - self.model.beta * kappa,
                                f=1.0, h=self.config.h_bulk)
        for part in TIMED[:5]:
            self.timings[part] += getattr(solution, f"{part}_seconds")
        self.last["pressure_iterations"] = solution.iterations
        require_finite(u=solution.vertex_u)
        return solution

    def _state(self, t, step):
        f = self.front
        solution = self._solve(f.X, f.F, f.kappa)
        return SurfaceState(t, step, f.X, f.F, f.kappa, solution.vertex_u, solution)

    def initial_state(self):
        """The initial surface, its geometric curvature and its pressure."""
        self.front = self._front(*initial_surface(self.shape, self.config.vertices))
        return self._state(0.0, 0)

    def step(self, state):
        """Advance ``state`` by one step in place (all fields or none: the front is
        copied back from ``state`` if the step fails after it moved)."""
        f = self.front
        t = (state.step + 1) * self.dt
        saved = (f.X, f.F, f.kappa, f.t, f.steps, dict(f.counters))
        try:
            start = time.perf_counter()
            f.advance(state.u)
            self.timings["front"] += time.perf_counter() - start
            require_finite(X=f.X, kappa=f.kappa)
            volume = f.volume()
            if not volume >= MIN_CELLS * self.config.h_bulk**3:
                raise SimulationError(
                    f"the tissue has shrunk to volume {volume:.3g} at t = {t:g}, fewer "
                    f"than {MIN_CELLS} cells of the bulk grid "
                    f"(h_bulk = {self.config.h_bulk:g})")
            solution = self._solve(f.X, f.F, f.kappa)
        except BaseException:
            f.X, f.F, f.kappa, f.t, f.steps, f.counters = saved
            raise
        f.t = t  # the count times dt, as in 2D, rather than a sum of dt
        state.t, state.step = t, state.step + 1
        state.X, state.F, state.kappa = f.X, f.F, f.kappa
        state.u, state.solution = solution.vertex_u, solution

    def diagnostics(self, state):
        """History row with the 3D meaning of the 2D columns: ``area`` the volume,
        ``perimeter`` the surface area, ``radius`` that of the sphere of equal volume,
        ``curvature_integral`` the lumped :math:`\\oint\\kappa\\,dA`, ``mass_rhs``
        :math:`Q|\\Gamma| - |\\Omega| + \\gamma\\oint\\kappa\\,dA`; then ``vertices``,
        ``triangles``, ``pressure_iterations``, ``cells`` (the kept bulk cells) and the
        remeshing counters of :class:`SurfaceFront` (operation counts, their volume
        changes, the integrated flux)."""
        front = self.front.diagnostics()
        row = {key: front[key] for key in ("t", "area", "perimeter", "radius",
                                           "curvature_integral", "vertices")}
        row["t"] = state.t
        row["mass_rhs"] = float(mass_balance_rhs(row["area"], row["perimeter"], self.model,
                                                 row["curvature_integral"]))
        row["triangles"] = len(state.F)
        row["pressure_iterations"] = self.last["pressure_iterations"]
        row["cells"] = len(state.solution.u)
        row.update({key: front.get(key, 0) for key in COUNTERS})
        return {key: float(value) for key, value in row.items()}

    def checkpoint(self, state):
        """What a continuation needs besides :meth:`snapshot`: the front's reference
        size and area (the remeshing target), its step count and its counters."""
        f = self.front
        attrs = {key: float(getattr(f, key)) for key in _FRONT_ATTRIBUTES}
        attrs["steps"] = int(f.steps)
        attrs.update({f"counter_{key}": value for key, value in f.counters.items()})
        return {}, attrs

    def restore(self, t, step, arrays, resume_arrays, resume_attrs):
        """The state of a :meth:`snapshot` with its :meth:`checkpoint`: the front rebuilt
        from the stored surface and attributes, the pressure solved again (the same
        data give the same ``u``, bit for bit)."""
        X = np.array(arrays["X"], dtype=np.float64)
        F = np.array(arrays["triangles"], dtype=np.int64)
        if X.ndim != 2 or X.shape[1] != 3:
            raise ValueError("the snapshot's X is not a 3D surface")
        self.front = f = self._front(X, F)
        for key in _FRONT_ATTRIBUTES:
            setattr(f, key, float(resume_attrs[key]))
        f.steps, f.t = int(resume_attrs["steps"]), float(t)
        # as stored: counts as integers, volumes as floats (h5py keeps the kinds)
        f.counters = {key[len("counter_"):]: getattr(value, "item", lambda: value)()
                      for key, value in resume_attrs.items() if key.startswith("counter_")}
        f.kappa = np.array(arrays["kappa"], dtype=np.float64)
        return self._state(float(t), int(step))

    def snapshot(self, state):
        """Vertices ``X`` (n, 3), ``triangles`` (m, 3), ``u_vertices``, ``kappa`` and the
        kept bulk cells (centres x, y, z, size h, u, fraction)."""
        s = state.solution
        x, y, z = s.centre.T
        return {"X": state.X, "triangles": state.F, "u_vertices": state.u,
                "kappa": state.kappa, "x": x, "y": y, "z": z, "h": np.full(len(x), s.h),
                "u": s.u, "fraction": s.fraction}
