"""What a scenario may contain: the top-level keys, the keys of each table and of each
initial shape, each with its converter and default."""

from __future__ import annotations

import operator
from typing import Any, Callable, NamedTuple

from .convert import (
    COEFFICIENT, COORDINATE, LENGTH, NAME_RE, NONNEGATIVE, PARAMETER, POINT, POINT_3D,
    POSITIVE, POSITIVE_INT, SEMI_AXES, SEMI_AXES_3D, SINGLE_LINE, Converter, array_of,
    checked, integer, list_of, one_of, scenario_error, string,
)

REQUIRED = object()

#: The highest mode number of a perturbed shape: the shapes are sampled at 4096 points
#: (``phasetumour.shapes.base.ParametricShape.n_samples``), four to its shortest wave;
#: a mode past the float range would not even convert (10**400 was a traceback).
MAX_MODE = 1024
MODE = checked(POSITIVE_INT, lambda n: n <= MAX_MODE, f"be <= {MAX_MODE}")

#: The most fixed steps (``t_end / dt``) and snapshot times (``t_end / snapshot_every``)
#: a run may ask for. The longest shipped run takes 3e4 steps and writes 300 snapshots;
#: past these a run never ends (``t_end / dt`` can even overflow) or its list of
#: snapshot times does not fit in memory, and a step or period typed wrongly is likelier.
MAX_STEPS = 10**9
MAX_SNAPSHOTS = 10**6


class Field(NamedTuple):
    convert: Converter
    # `REQUIRED`, a raw value, or a function of the keys validated before this one;
    # defaults go through `convert` too, so each scenario gets its own fresh lists.
    default: Any = REQUIRED


def _solver_name(key: str, value: Any) -> str:
    """One of the registered solvers (asked when a file is read, not at import)."""
    from ..core.solvers import names

    return one_of(names())(key, value)


_TOP = {
    # the name becomes the output file name, so keep it to a safe alphabet
    "name": Field(checked(string, NAME_RE.fullmatch, "match [A-Za-z0-9._-]+")),
    "description": Field(SINGLE_LINE),
    "solver": Field(_solver_name, "phase-field"),
    # the dimension of space: 3 takes the 3D shapes (and a solver that runs in 3D)
    "dimension": Field(checked(integer, lambda d: d in (2, 3), "be 2 or 3"), 2),
    "figure": Field(SINGLE_LINE, ""),
    "paper_solvers": Field(
        checked(list_of(_solver_name, "solver names", min_length=1),
                 lambda v: len(set(v)) == len(v), "not repeat a solver"),
        lambda clean: [clean["solver"]],
    ),
    "figure_times": Field(
        checked(list_of(NONNEGATIVE, "times >= 0"),
                 lambda v: all(a < b for a, b in zip(v, v[1:])), "be increasing"),
        [],
    ),
}
# Keys that say how the paper shows a run, not how it is computed: a finished run whose
# scenario differs from another only in these is the same simulation.
PRESENTATION_KEYS = ("description", "figure", "paper_solvers", "figure_times")


class _Shape(NamedTuple):
    fields: dict
    size_key: str  # the key blamed when the shape does not fit in the box
    # initial -> [(center, (half-width in x, half-width in y[, in z])), ...]: axis-aligned
    # boxes that together contain the shape (conservative for the perturbed shapes)
    pieces: Callable[[dict], list]
    # initial -> (key, its least length): what a grid must resolve
    smallest: Callable[[dict], tuple]
    dimension: int = 2


def _polar_reach(s: dict) -> float:
    return s["radius"] + sum(abs(a) + abs(b) for _, a, b in s["modes"])


_CENTER = Field(POINT, [0, 0])
SHAPE_TABLE = {
    "circle": _Shape(
        {"radius": Field(LENGTH), "center": _CENTER},
        "radius",
        lambda s: [(s["center"], (s["radius"], s["radius"]))],
        lambda s: ("radius", s["radius"]),
    ),
    "ellipse": _Shape(
        {"semi_axes": Field(SEMI_AXES), "center": _CENTER},
        "semi_axes",
        lambda s: [(s["center"], tuple(s["semi_axes"]))],
        lambda s: ("semi_axes", min(s["semi_axes"])),
    ),
    "circles": _Shape(
        {
            "centers": Field(list_of(POINT, "[x, y] points", min_length=1)),
            "radii": Field(list_of(LENGTH, "positive numbers", min_length=1)),
        },
        "radii",
        lambda s: [(c, (r, r)) for c, r in zip(s["centers"], s["radii"])],
        lambda s: ("radii", min(s["radii"])),
    ),
    "polar": _Shape(
        {
            "radius": Field(LENGTH),
            "center": _CENTER,
            "modes": Field(
                list_of(
                    array_of(MODE, COORDINATE, COORDINATE, what="[n, a_n, b_n]"),
                    "[n, a_n, b_n] modes",
                )
            ),
        },
        "radius",
        lambda s: [(s["center"], (_polar_reach(s), _polar_reach(s)))],
        lambda s: ("radius", s["radius"]),
    ),
    "perturbed-ellipse": _Shape(
        {
            "semi_axes": Field(SEMI_AXES),
            "center": _CENTER,
            "amplitude": Field(COORDINATE),
            "mode": Field(MODE),
        },
        "amplitude",
        lambda s: [(s["center"], (max(s["semi_axes"]) + abs(s["amplitude"]),) * 2)],
        lambda s: ("semi_axes", min(s["semi_axes"])),
    ),
}
_CENTER_3D = Field(POINT_3D, [0, 0, 0])
SHAPE_TABLE.update({
    "sphere": _Shape(
        {"radius": Field(LENGTH), "center": _CENTER_3D},
        "radius",
        lambda s: [(s["center"], (s["radius"],) * 3)],
        lambda s: ("radius", s["radius"]),
        3,
    ),
    "ellipsoid": _Shape(
        {"semi_axes": Field(SEMI_AXES_3D), "center": _CENTER_3D},
        "semi_axes",
        lambda s: [(s["center"], tuple(s["semi_axes"]))],
        lambda s: ("semi_axes", min(s["semi_axes"])),
        3,
    ),
    "spheres": _Shape(
        {
            "centers": Field(list_of(POINT_3D, "[x, y, z] points", min_length=1)),
            "radii": Field(list_of(LENGTH, "positive numbers", min_length=1)),
        },
        "radii",
        lambda s: [(c, (r,) * 3) for c, r in zip(s["centers"], s["radii"])],
        lambda s: ("radii", min(s["radii"])),
        3,
    ),
})
SHAPES = tuple(SHAPE_TABLE)


def shapes_of(dimension: int) -> tuple:
    """The names of the initial shapes in ``dimension`` dimensions."""
    return tuple(name for name, shape in SHAPE_TABLE.items() if shape.dimension == dimension)


_SHAPE_KEY = {"shape": Field(one_of(SHAPES))}


def _initial_fields(raw: dict) -> dict:
    """The keys of [initial] depend on its shape, so look that up first."""
    if "shape" not in raw:
        raise scenario_error("initial.shape", "missing")
    shape = _SHAPE_KEY["shape"].convert("initial.shape", raw["shape"])
    return {**_SHAPE_KEY, **SHAPE_TABLE[shape].fields}


_TABLES: dict[str, dict | Callable[[dict], dict]] = {
    "model": {
        "Q": Field(PARAMETER),
        "alpha": Field(PARAMETER),
        "beta": Field(COEFFICIENT),
        "gamma": Field(COEFFICIENT, 0.0),
    },
    "initial": _initial_fields,
    "output": {
        "t_end": Field(POSITIVE),
        "snapshot_every": Field(POSITIVE),
    },
}

_RELATIONS = {"<": operator.lt, "<=": operator.le}
