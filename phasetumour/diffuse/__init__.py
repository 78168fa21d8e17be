"""The diffuse-interface (phase-field) solver on the adaptive quadtree.

The pipeline: :mod:`.phasefield` (profile, zeta, delta), :mod:`.kernels` (the compiled
operators) with their numpy references in :mod:`.operators`, :mod:`.multigrid` (the
tree multigrid), :mod:`.pressure` (the diffuse-domain Robin solve), :mod:`.allen_cahn`
(the projected Allen-Cahn update), :mod:`.topology` and :mod:`.contour` (measures of the
zero level set), :mod:`.timestep` (``dt = "auto"``) and :mod:`.stepper`, which makes one
time step of them. Importing the package registers the solver as ``"phase-field"``.
"""

from ..core.solvers import Solver, register
from ..core.xdmf import Cells
from . import settings

register(Solver(
    name="phase-field",
    table="phase_field",
    settings=settings.FIELDS,
    config=settings.PhaseFieldConfig,
    relations=settings.RELATIONS,
    checks=(settings.check_dt, settings.check_levels, settings.check_fits,
            settings.check_step_count),
    stepper="phasetumour.diffuse.stepper:PhaseFieldStepper",
    bench="phasetumour.diffuse.bench:main",
    quick="phasetumour.diffuse.settings:quick_overrides",
    warnings="phasetumour.diffuse.diagnostics:warnings",
    drawn=("u", "phi"),
    domain=lambda config: config.box,
    colour="k",
    bench_plot=True,
    meshes=(Cells("cells", data=("phi", "u", "kappa", "h")),),
    dimensions=(2, 3),
))
