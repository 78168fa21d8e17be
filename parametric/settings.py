"""The ``[parametric]`` table of a scenario: its keys and the config built from it."""

from dataclasses import dataclass

from phasetumour.scenario.convert import POSITIVE, checked, integer
from phasetumour.scenario.schema import Field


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
    "vertices": Field(checked(integer, lambda n: n >= 8, "be >= 8")),
    "h_bulk": Field(POSITIVE),
}


def quick_overrides(scenario):
    """The ``--set`` overrides of ``paper --quick`` for the ``[parametric]`` table."""
    p = scenario.parametric
    return [f"parametric.dt={min(max(p.dt, 5e-3), 10 * p.dt)!r}",
            f"parametric.vertices={max(p.vertices // 2, min(p.vertices, 96))}",
            f"parametric.h_bulk={min(max(p.h_bulk, 0.1), 2 * p.h_bulk)!r}"]
