"""The validated scenario: :class:`Scenario` and the tables it holds, and the one error
every invalid input raises."""

from __future__ import annotations

from dataclasses import dataclass

SOLVERS = ("phase-field", "parametric")
COUPLINGS = ("consistent", "paper")


class ScenarioError(ValueError):
    """A scenario file, string or override is invalid.

    The message is a single line that names the offending key with its section
    (``phase_field.dt: ...``), or the file or override when the problem is there.
    """




@dataclass(frozen=True)
class PhaseFieldConfig:
    """Discretisation of the diffuse-interface scheme (docs/design.md section 3).

    Attributes
    ----------
    epsilon : float
        Interface width parameter; the profile is ``sin(d/epsilon)`` over ``|d| < pi*epsilon/2``.
    dt : float or "auto"
        Time step, ``dt < epsilon**2/(beta+gamma)``; ``"auto"`` lets the stepper choose
        each step (:mod:`phasetumour.timestep`).
    dt_tol : float
        With ``dt = "auto"``: the largest change of phi in one step (the front then moves
        at most about ``dt_tol * epsilon`` per step).
    box : float
        Half-width of the computational square ``D = [-box, box]**2``.
    h_fine, h_interior, h_coarse : float
        Target cell sizes on the interface band, inside (``phi = 1``) and outside (``phi = -1``).
    buffer : float
        Width of the band of fine cells added around ``|phi| < 1``.
    pressure_tol : float
        Relative residual of the first pressure solve on a grid, and the floor of all.
    pressure_step_tol : float
        Fraction of its warm start's residual a later pressure solve leaves
        (:mod:`phasetumour.pressure`); 0 solves every step to ``pressure_tol``.
    ac_tol : float
        Complementarity residual at which the Allen-Cahn solve stops.
    coupling : str
        How pressure and curvature enter the diffuse interface: ``"paper"`` (the paper's
        scheme) or ``"consistent"`` (docs/design.md section 3.6, the default).
    """

    epsilon: float
    dt: float | str
    box: float
    h_fine: float
    h_interior: float
    h_coarse: float
    buffer: float
    pressure_tol: float
    ac_tol: float
    coupling: str = "consistent"
    pressure_step_tol: float = 0.1
    dt_tol: float = 0.05


@dataclass(frozen=True)
class ParametricConfig:
    """Discretisation of the front-tracking scheme (docs/design.md section 6).

    Attributes
    ----------
    dt : float
        Time step.
    vertices : int
        Number of polygon vertices at t = 0; their spacing is kept near the initial one.
    h_bulk : float
        Cell size of the Cartesian grid of the cut-cell pressure solve.
    """

    dt: float
    vertices: int
    h_bulk: float


@dataclass(frozen=True)
class OutputConfig:
    """When the run stops and how often it writes a snapshot."""

    t_end: float
    snapshot_every: float


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name, description, solver : str
    figure : str
        The paper's label of the figure (or section) the scenario reproduces, or "".
    paper_solvers : tuple of str
        The solvers the paper used for it (default: ``[solver]``); ``python -m
        phasetumour paper`` runs each of them.
    figure_times : tuple of float
        The times the paper's figure shows (increasing), or empty. The gallery shows
        them when the scenario's ``output.t_end`` reaches the last one (a time the run
        stopped before is a blank panel); otherwise, or with no times given, it spreads
        its panels over the stored snapshots.
    model : dict
        Floats ``Q``, ``alpha``, ``beta``, ``gamma`` (gamma filled in).
    initial : dict
        ``shape`` and its parameters, ``center`` filled in; coordinates and sizes as
        floats (lists of floats), mode numbers as ints.
    phase_field : PhaseFieldConfig or None
        Present when the file has a ``[phase_field]`` table (required for that solver).
    output : OutputConfig
    parametric : ParametricConfig or None
        Present when the file has a ``[parametric]`` table (required for that solver).
    text : str
        TOML text of the document after overrides (``dumps`` of it): what to store
        with the results so that the run can be repeated.
    path : str or None
        The file it came from, if any.
    """

    name: str
    description: str
    solver: str
    model: dict
    initial: dict
    phase_field: PhaseFieldConfig | None
    output: OutputConfig
    text: str
    path: str | None = None
    parametric: ParametricConfig | None = None
    figure: str = ""
    paper_solvers: tuple = ()
    figure_times: tuple = ()
