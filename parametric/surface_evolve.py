r"""A triangulated front over many steps: step, checks, remeshing, counters
(docs/design.md §6.9).

:class:`SurfaceFront` holds :math:`\Gamma_h^n` and advances it by
``equation_ParametricFEM_v_f2`` (:func:`parametric.surface_front.surface_step`). After
each step it

1. stops the run (:class:`~phasetumour.core.errors.SimulationError`, naming the time) if
   a triangle turned over or, every ``check_every`` steps, if two triangles cross
   (:mod:`parametric.intersect`); the state is then still the one before the step, as
   the 2D solver leaves it for the last snapshot;
2. remeshes (:func:`parametric.remesh.remesh`) to the target edge length
   :math:`h = h_0\sqrt{|\Gamma_h^n|/|\Gamma_h^0|}`, which follows the surface's growth
   or shrinkage, so the number of vertices stays about constant;
3. accumulates the operations' counts and volume changes in :attr:`counters`, and
   :math:`\int\!\oint V\,dA\,dt` (the step's own :math:`\sum_j M_j V_j \Delta t`) for the
   volume balance;
4. keeps the Robin curvature data :attr:`kappa` of the step
   (:func:`parametric.surface_front.step_curvature`, computed before remeshing and
   carried through it as in 2D; the smoothing's small tangential moves do not
   re-interpolate it). Before the first step it is the geometric
   :func:`parametric.surface.curvature` of :math:`\Gamma_h^0`.
"""

from __future__ import annotations

import numpy as np

from phasetumour.core.errors import SimulationError

from . import intersect, remesh, surface, surface_front

__all__ = ["SurfaceFront"]


class SurfaceFront:
    """A closed triangulated front moved by :math:`V = u/\\alpha + b\\kappa`.

    Parameters
    ----------
    X, F : ndarray
        Initial surface (outward-oriented triangles).
    alpha, b : float
        :math:`\\alpha > 0`, :math:`b = \\beta + \\gamma \\ge 0`.
    dt : float
        Time step.
    band : (float, float)
        Edges outside ``band * h`` are collapsed or split.
    check_every : int
        Steps between two full self-intersection checks (inverted triangles are checked
        every step).
    method : {"splu", "cg"}
        Linear solver of the step.
    remesh_every : int
        Steps between two remeshing passes; 0 disables remeshing.
    """

    def __init__(self, X, F, alpha: float, b: float, dt: float, *, band=(0.6, 1.5),
                 check_every: int = 1, method: str = "cg", remesh_every: int = 1):
        self.X = np.array(X, dtype=float)
        self.F = np.array(F, dtype=np.int64)
        self.alpha, self.b, self.dt = float(alpha), float(b), float(dt)
        self.band = band
        self.check_every = int(check_every)
        self.remesh_every = int(remesh_every)
        self.method = method
        self.t = 0.0
        self.steps = 0
        self.h0 = float(surface.edge_lengths(self.X, self.F).mean())
        self.area0 = surface.area(self.X, self.F)
        self.volume0 = surface.volume(self.X, self.F)
        #: operation counts, their volume changes, and the integrated flux
        self.counters = {"flux": 0.0}
        #: vertex curvature for the next Robin condition (-2/R on a sphere)
        self.kappa = surface.curvature(self.X, self.F)

    @property
    def target(self) -> float:
        """Target edge length :math:`h_0\\sqrt{|\\Gamma_h|/|\\Gamma_h^0|}`."""
        return self.h0 * np.sqrt(surface.area(self.X, self.F) / self.area0)

    def volume(self) -> float:
        """Enclosed volume :math:`|\\Omega_h|`."""
        return surface.volume(self.X, self.F)

    def radius(self) -> float:
        """Radius of the sphere of equal volume."""
        return (3.0 * self.volume() / (4.0 * np.pi)) ** (1.0 / 3.0)

    def advance(self, u=0.0) -> None:
        """One step driven by the vertex pressure ``u`` (scalar or per vertex)."""
        X_new = surface_front.surface_step(self.X, self.F, u, self.alpha, self.b, self.dt,
                                           method=self.method, rtol=1e-10)
        t_new = self.t + self.dt
        if not np.all(np.isfinite(X_new)):
            raise SimulationError(f"the front is not finite at t = {t_new:.6g}")
        full = self.check_every > 0 and (self.steps + 1) % self.check_every == 0
        if full:
            intersect.check_surface(X_new, self.F, t_new, X_old=self.X)
        elif intersect.inverted_faces(self.X, X_new, self.F).size:
            intersect.check_surface(X_new, self.F, t_new, X_old=self.X)
        # sum_j M_j V_j dt over the step's own V: what the volume should change by
        V = surface_front.normal_velocity(self.X, X_new, self.F, self.dt)
        M = surface.lumped_mass(self.X, self.F)
        self.counters["flux"] += float(np.dot(M, V)) * self.dt
        if self.b > 0:
            self.kappa = surface_front.step_curvature(self.X, X_new, self.F, u, self.alpha,
                                                      self.b, self.dt)
        else:  # kappa does not enter the model (beta = 0): the geometric one, for reports
            self.kappa = surface.curvature(X_new, self.F)
        self.X, self.t, self.steps = X_new, t_new, self.steps + 1
        if self.remesh_every and self.steps % self.remesh_every == 0:
            self.X, self.F, (self.kappa,), _ = remesh.remesh(
                self.X, self.F, self.target, band=self.band, values=(self.kappa,),
                counters=self.counters)

    def diagnostics(self) -> dict:
        """One history row with the 3D meaning of the 2D columns (docs/design.md §7.2):
        ``area`` the volume, ``perimeter`` the surface area, ``radius`` that of the
        sphere of equal volume, ``curvature_integral`` the lumped
        :math:`\\oint\\kappa\\,dA` (:func:`parametric.surface.curvature_integral`), then
        ``vertices`` and the remeshing counters."""
        row = {"t": self.t, "area": self.volume(), "perimeter": surface.area(self.X, self.F),
               "radius": self.radius(),
               "curvature_integral": surface.curvature_integral(self.X, self.F),
               "vertices": len(self.X)}
        row.update(self.counters)
        return row

    def remesh_volume_change(self) -> float:
        """Signed volume change caused by all remeshing operations so far."""
        return sum(v for k, v in self.counters.items() if k.startswith("dV_"))
