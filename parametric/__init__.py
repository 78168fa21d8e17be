"""Polygon front-tracking solver with a cut-cell bulk solve.

:mod:`.curve` (polygon geometry), :mod:`.front` (the Dziuk step), :mod:`.spacing`
(vertex control), :mod:`.cutcell` (the cut-cell geometry by edge integrals, with the
shapely clipping of :mod:`.cutcell_shapely` as its reference), :mod:`.bulk` (the
cut-cell Robin solve) and :mod:`.simulation` (one time step). Importing the package
registers the solver as ``"parametric"``.

In 3D (a scenario's ``dimension = 3``) the same registration runs a triangulated front:
:mod:`.surface`, :mod:`.surface_shapes`, :mod:`.surface_front`, :mod:`.remesh`,
:mod:`.intersect` and :mod:`.surface_evolve` (the front over many steps), with the 3D
cut-cell pressure of :mod:`.cutcell3d` (geometry; apertures from :mod:`.section3d`,
boundary pieces from :mod:`.clip3d`), :mod:`.bulk3d` (the solve), :mod:`.multigrid3d`
(its geometric hierarchy) and :mod:`.reconstruct3d` (vertex values);
:mod:`.simulation3d` is its step and :mod:`.steppers` picks the stepper by dimension.
"""

from phasetumour.core.solvers import Solver, register
from phasetumour.core.xdmf import Cells, Polygon, Triangles

from . import settings

register(Solver(
    name="parametric",
    table="parametric",
    settings=settings.FIELDS,
    config=settings.ParametricConfig,
    stepper="parametric.steppers:make",
    bench="parametric.bench:main",
    quick="parametric.settings:quick_overrides",
    checks=(settings.check_grid, settings.check_surface, settings.check_step_count),
    drawn=("u",),
    colour="tab:red",
    dimensions=(2, 3),
    # the polygon in 2D, the triangulated surface in 3D: each mesh shows the snapshots
    # it applies to
    meshes=(Polygon("front", data=("u_vertices", "kappa")),
            Triangles("surface", data=("u_vertices", "kappa")),
            Cells("bulk", data=("u", "fraction"))),
))
