"""The ``[phase_field]`` table of a scenario: its keys, their rules and the config
built from it."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..scenario.config import ScenarioError
from ..scenario.convert import LENGTH, POSITIVE, checked, number, one_of, scenario_error
from ..scenario.schema import SHAPE_TABLE, Field
from ..scenario.validate import check_steps

COUPLINGS = ("consistent", "paper")

#: The finest quadtree level ``build_quadtree`` builds (cells of ``2 box / 2**15``);
#: the grid package may not be imported here, so a test ties the two together.
MAX_LEVEL = 15


@dataclass(frozen=True)
class PhaseFieldConfig:
    """Discretisation of the diffuse-interface scheme (docs/design.md section 3).

    Attributes
    ----------
    epsilon : float
        Interface width parameter; the profile is ``sin(d/epsilon)`` over ``|d| < pi*epsilon/2``.
    dt : float or "auto"
        Time step, ``dt < epsilon**2/(beta+gamma)``; ``"auto"`` lets the stepper choose
        each step (:mod:`phasetumour.diffuse.timestep`).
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
        Relative residual of a pressure solve with no earlier one to go by (the first of
        a run), and the floor of all.
    pressure_step_tol : float
        Fraction of its warm start's residual a later pressure solve leaves
        (:mod:`phasetumour.diffuse.pressure`); 0 solves every step to ``pressure_tol``.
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
    pressure_step_tol: float = 0.3
    dt_tol: float = 0.05


def _time_step(key, value):
    """A positive number, or "auto" (the stepper chooses every step)."""
    if value == "auto":
        return value
    if isinstance(value, str):
        raise scenario_error(key, f'must be a positive number or "auto", got string {value!r}')
    return POSITIVE(key, value)


FIELDS = {
    "epsilon": Field(LENGTH),
    "dt": Field(_time_step),
    "dt_tol": Field(checked(number, lambda x: 0 < x <= 0.5, "be in (0, 0.5]"), 0.05),
    "box": Field(LENGTH),
    "h_fine": Field(LENGTH),
    "h_interior": Field(LENGTH),
    "h_coarse": Field(LENGTH),
    "buffer": Field(POSITIVE, lambda pf: 4.0 * pf["h_fine"]),
    "pressure_tol": Field(checked(number, lambda x: 0 < x < 1, "be in (0, 1)"), 1e-8),
    "pressure_step_tol": Field(checked(number, lambda x: 0 <= x < 1, "be in [0, 1)"), 0.3),
    "ac_tol": Field(POSITIVE, 1e-5),
    "coupling": Field(one_of(COUPLINGS), "consistent"),
}

RELATIONS = (
    ("h_fine", "<=", "h_interior", "the interface band is the finest part of the grid"),
    ("h_interior", "<=", "h_coarse", "the outside is the coarsest part of the grid"),
    ("h_fine", "<", "epsilon", "the interface profile must be resolved"),
)


def _short(bound: float, limit: float) -> str:
    """Fewest significant digits (>= 2) that show ``bound`` without passing ``limit``."""
    for digits in range(2, 18):
        text = f"{bound:.{digits}g}"
        if float(text) == bound or float(text) < limit:
            return text
    return repr(bound)


def check_dt(doc: dict) -> None:
    # Backward Euler on eps*phi_t = b*eps*Lap(phi) + (b/eps)*phi + ... : the concave
    # part of the double obstacle is implicit, so the step operator is monotone
    # (and the variational inequality uniquely solvable) only for dt < eps^2/b.
    pf, m = doc.get("phase_field"), doc["model"]
    if pf is None:
        return
    bound = pf["epsilon"] ** 2 / (m["beta"] + m["gamma"])
    if pf["dt"] == "auto":
        return  # the stepper keeps every step below the bound
    if not pf["dt"] < bound:
        raise ScenarioError(
            f"phase_field.dt: {pf['dt']!r} >= epsilon^2/(beta+gamma) = {_short(bound, pf['dt'])}; "
            "the Allen-Cahn problem is strictly monotone only when dt < epsilon^2/b"
        )


def check_levels(doc: dict) -> None:
    # level_for(box, h) = ceil(log2(2 box / h) - 1e-9), compared without the logarithm
    # so that a ratio past the float range is refused rather than overflowing
    pf = doc.get("phase_field")
    if pf is None:
        return
    across = 2.0 * pf["box"] / pf["h_fine"]
    if not across <= 2.0 ** (MAX_LEVEL + 1e-9):
        raise scenario_error(
            "phase_field.h_fine",
            f"2 box / h_fine = {across:.4g} cells across the box, more than the "
            f"quadtree's 2**{MAX_LEVEL} = {2**MAX_LEVEL}: h_fine must be >= "
            f"{2.0 * pf['box'] / 2**MAX_LEVEL:.4g} for box = {pf['box']!r}",
        )


def check_step_count(doc: dict) -> None:
    check_steps(doc, "phase_field")


def check_fits(doc: dict) -> None:
    # The initial profile needs the whole band |d| < pi*eps/2 inside D, clear of the
    # boundary cells (the solver stops when the band touches them).
    init, pf = doc["initial"], doc.get("phase_field")
    if pf is None:
        return
    shape = SHAPE_TABLE[init["shape"]]
    reach = max(
        abs(c[axis]) + half[axis] for c, half in shape.pieces(init)
        for axis in range(len(half))
    )
    margin = math.pi * pf["epsilon"] / 2 + pf["h_fine"]
    if reach + margin > pf["box"]:
        raise scenario_error(
            f"initial.{shape.size_key}",
            f"the initial shape ({init['shape']} of {', '.join(shape.fields)}) reaches "
            f"{reach:.4g} from the origin along an axis, "
            f"more than phase_field.box - pi*epsilon/2 - h_fine = {pf['box'] - margin:.4g} "
            "(the interface band must fit in the box)",
        )
    # Smaller than a cell the shape is not seen, and its extreme aspect ratios overflowed
    # the ellipse's foot-point solve; above h_fine it is within 2**15 of the box.
    key, size = shape.smallest(init)
    if not size >= pf["h_fine"]:
        raise scenario_error(
            f"initial.{key}",
            f"{size!r} is below one fine cell, phase_field.h_fine = {pf['h_fine']!r}: "
            "the grid cannot resolve the initial shape",
        )


def quick_overrides(scenario):
    """The ``--set`` overrides of ``paper --quick`` for the ``[phase_field]`` table."""
    pf = scenario.phase_field
    # A coarser interface, but not wider than alpha / 2: the velocity u / alpha
    # magnifies the diffuse-interface error in u (at alpha = 0.1, epsilon = 0.1 the
    # ellipse-a0.1-b0.1 run had 2.8 times the parametric area at t = 1).
    eps = max(pf.epsilon, min(0.1, scenario.model["alpha"] / 2))
    # in 3D the band's cells go as (1/h)^2 and the step's work with them: twice the
    # width on cells of eps/2 (the oblate spheroid: 3 s to t = 1)
    eps, per_cell = (max(eps, 0.2), 2) if scenario.dimension == 3 else (eps, 3)
    b = scenario.model["beta"] + scenario.model["gamma"]
    # dt <= alpha eps / 5: with alpha = 0.1, eps = 0.05 a step of 2e-3 made the
    # radius of radial-a0.1-b0.1 oscillate from step to step, 1e-3 did not.
    if pf.dt == "auto":
        dt = "auto"  # the stepper keeps to both bounds itself
    else:
        dt = min(max(pf.dt, 2e-3), scenario.model["alpha"] * eps / 5)
        if b > 0:
            dt = min(dt, 0.25 * eps**2 / b)
    return [f"phase_field.epsilon={eps!r}", f"phase_field.h_fine={eps / per_cell!r}",
            f"phase_field.h_interior={max(pf.h_interior, 0.125)!r}",
            f"phase_field.h_coarse={max(pf.h_coarse, 0.5)!r}",
            f"phase_field.dt={dt if dt == 'auto' else repr(dt)}"]
