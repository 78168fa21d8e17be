"""Polygon front-tracking solver with a cut-cell bulk solve.

:mod:`.curve` (polygon geometry), :mod:`.front` (the Dziuk step), :mod:`.spacing`
(vertex control), :mod:`.cutcell` (the cut-cell geometry by edge integrals, with the
shapely clipping of :mod:`.cutcell_shapely` as its reference), :mod:`.bulk` (the
cut-cell Robin solve) and :mod:`.simulation` (one time step). Importing the package
registers the solver as ``"parametric"``.

The 3D cut-cell pressure of a closed triangulated body, used on its own so far:
:mod:`.cutcell3d` (geometry; apertures from :mod:`.section3d`, boundary pieces from
:mod:`.clip3d`), :mod:`.bulk3d` (the solve), :mod:`.multigrid3d` (its geometric
hierarchy) and :mod:`.reconstruct3d` (vertex values).
"""

from phasetumour.core.solvers import Solver, register
from phasetumour.core.xdmf import Cells, Polygon

from . import settings

register(Solver(
    name="parametric",
    table="parametric",
    settings=settings.FIELDS,
    config=settings.ParametricConfig,
    stepper="parametric.simulation:ParametricStepper",
    bench="parametric.bench:main",
    quick="parametric.settings:quick_overrides",
    checks=(settings.check_grid, settings.check_step_count),
    drawn=("u",),
    colour="tab:red",
    meshes=(Polygon("front", data=("u_vertices", "kappa")),
            Cells("bulk", data=("u", "fraction"))),
))
