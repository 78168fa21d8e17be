"""The ``[parametric]`` table of a scenario: its keys and the config built from it."""

from dataclasses import dataclass

from phasetumour.scenario.convert import LENGTH, POSITIVE, checked, integer, scenario_error
from phasetumour.scenario.schema import SHAPE_TABLE, Field
from phasetumour.scenario.validate import check_steps

#: Most vertices of the initial polygon: the shipped runs use at most 812; a billion
#: would not fit in memory, and 2**63 wrapped to an empty polygon.
MAX_VERTICES = 10**6
#: Most cut-cell grid cells across the polygon's bounding box in x or y, as many as the
#: phase field's finest quadtree level; far more overflowed the grid's shape (a
#: segmentation fault at h_bulk = 1e-300).
MAX_CELLS_ACROSS = 2**15
#: Most cells of h_bulk between the origin and the polygon: the cut-cell geometry works
#: in coordinates relative to the grid and failed at 5e8 (a shape at x = 1e7, h_bulk =
#: 0.02); 5e7 gave the same pressure as at the origin.
MAX_CELLS_OUT = 2**20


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


FIELDS = {
    "dt": Field(POSITIVE),
    "vertices": Field(checked(checked(integer, lambda n: n >= 8, "be >= 8"),
                              lambda n: n <= MAX_VERTICES, f"be <= {MAX_VERTICES}")),
    "h_bulk": Field(LENGTH),
}


def check_grid(doc):
    """The cut-cell grid of the initial shape (a box around its conservative bounding
    boxes) must be representable: not too many cells across, not too far out."""
    p, init = doc.get("parametric"), doc["initial"]
    if p is None:
        return
    shape = SHAPE_TABLE[init["shape"]]
    pieces = shape.pieces(init)
    lo = [min(c[axis] - half[axis] for c, half in pieces) for axis in (0, 1)]
    hi = [max(c[axis] + half[axis] for c, half in pieces) for axis in (0, 1)]
    h = p["h_bulk"]
    span, reach = max(b - a for a, b in zip(lo, hi)), max(abs(v) for v in lo + hi)
    if not span / h <= MAX_CELLS_ACROSS:
        raise scenario_error(
            "parametric.h_bulk",
            f"the initial shape ({init['shape']} of {', '.join(shape.fields)}) spans "
            f"{span:.4g} in x or y, {span / h:.4g} cells of h_bulk = {h!r}, more than "
            f"{MAX_CELLS_ACROSS}",
        )
    key, size = shape.smallest(init)
    if not size >= h:
        raise scenario_error(
            f"initial.{key}",
            f"{size!r} is below one cut cell, parametric.h_bulk = {h!r}: the grid cannot "
            "resolve the initial shape",
        )
    if not reach / h <= MAX_CELLS_OUT:
        key = "initial.centers" if init["shape"] == "circles" else "initial.center"
        raise scenario_error(
            key,
            f"the initial shape ({init['shape']} of {', '.join(shape.fields)}) reaches "
            f"{reach:.4g} from the origin, "
            f"{reach / h:.4g} cells of parametric.h_bulk = {h!r}, more than "
            f"{MAX_CELLS_OUT}: the cut-cell geometry loses its precision so far out",
        )


def check_step_count(doc):
    check_steps(doc, "parametric")


def quick_overrides(scenario):
    """The ``--set`` overrides of ``paper --quick`` for the ``[parametric]`` table."""
    p = scenario.parametric
    return [f"parametric.dt={min(max(p.dt, 5e-3), 10 * p.dt)!r}",
            f"parametric.vertices={max(p.vertices // 2, min(p.vertices, 96))}",
            f"parametric.h_bulk={min(max(p.h_bulk, 0.1), 2 * p.h_bulk)!r}"]
