"""What a scenario may contain: the top-level keys, the keys of each table and of each
initial shape, each with its converter and default."""

from __future__ import annotations

import operator
from typing import Any, Callable, NamedTuple

from .config import COUPLINGS, SOLVERS
from .convert import (
    _NAME_RE, _NONNEGATIVE, _POINT, _POSITIVE, _POSITIVE_INT, _SEMI_AXES, _SINGLE_LINE,
    Converter, _array, _checked, _error, _integer, _list_of, _number, _one_of, _string,
)

_REQUIRED = object()


class _Field(NamedTuple):
    convert: Converter
    # `_REQUIRED`, a raw value, or a function of the keys validated before this one;
    # defaults go through `convert` too, so each scenario gets its own fresh lists.
    default: Any = _REQUIRED


_TOP = {
    # the name becomes the output file name, so keep it to a safe alphabet
    "name": _Field(_checked(_string, _NAME_RE.fullmatch, "match [A-Za-z0-9._-]+")),
    "description": _Field(_SINGLE_LINE),
    "solver": _Field(_one_of(SOLVERS), "phase-field"),
    "figure": _Field(_SINGLE_LINE, ""),
    "paper_solvers": _Field(
        _checked(_list_of(_one_of(SOLVERS), "solver names", min_length=1),
                 lambda v: len(set(v)) == len(v), "not repeat a solver"),
        lambda clean: [clean["solver"]],
    ),
    "figure_times": _Field(
        _checked(_list_of(_NONNEGATIVE, "times >= 0"),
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
    # initial -> [(center, (half-width in x, half-width in y)), ...]: axis-aligned boxes
    # that together contain the shape (conservative for the perturbed shapes)
    pieces: Callable[[dict], list]


def _polar_reach(s: dict) -> float:
    return s["radius"] + sum(abs(a) + abs(b) for _, a, b in s["modes"])


_CENTER = _Field(_POINT, [0, 0])
_SHAPES = {
    "circle": _Shape(
        {"radius": _Field(_POSITIVE), "center": _CENTER},
        "radius",
        lambda s: [(s["center"], (s["radius"], s["radius"]))],
    ),
    "ellipse": _Shape(
        {"semi_axes": _Field(_SEMI_AXES), "center": _CENTER},
        "semi_axes",
        lambda s: [(s["center"], tuple(s["semi_axes"]))],
    ),
    "circles": _Shape(
        {
            "centers": _Field(_list_of(_POINT, "[x, y] points", min_length=1)),
            "radii": _Field(_list_of(_POSITIVE, "positive numbers", min_length=1)),
        },
        "radii",
        lambda s: [(c, (r, r)) for c, r in zip(s["centers"], s["radii"])],
    ),
    "polar": _Shape(
        {
            "radius": _Field(_POSITIVE),
            "center": _CENTER,
            "modes": _Field(
                _list_of(
                    _array(_POSITIVE_INT, _number, _number, what="[n, a_n, b_n]"),
                    "[n, a_n, b_n] modes",
                )
            ),
        },
        "radius",
        lambda s: [(s["center"], (_polar_reach(s), _polar_reach(s)))],
    ),
    "perturbed-ellipse": _Shape(
        {
            "semi_axes": _Field(_SEMI_AXES),
            "center": _CENTER,
            "amplitude": _Field(_number),
            "mode": _Field(_POSITIVE_INT),
        },
        "amplitude",
        lambda s: [(s["center"], (max(s["semi_axes"]) + abs(s["amplitude"]),) * 2)],
    ),
}
SHAPES = tuple(_SHAPES)

_SHAPE_KEY = {"shape": _Field(_one_of(SHAPES))}


def _initial_fields(raw: dict) -> dict:
    """The keys of [initial] depend on its shape, so look that up first."""
    if "shape" not in raw:
        raise _error("initial.shape", "missing")
    shape = _SHAPE_KEY["shape"].convert("initial.shape", raw["shape"])
    return {**_SHAPE_KEY, **_SHAPES[shape].fields}


def _time_step(key: str, value: Any) -> float | str:
    """A positive number, or "auto" (the stepper chooses every step)."""
    if value == "auto":
        return value
    if isinstance(value, str):
        raise _error(key, f'must be a positive number or "auto", got string {value!r}')
    return _POSITIVE(key, value)


_TABLES: dict[str, dict | Callable[[dict], dict]] = {
    "model": {
        "Q": _Field(_POSITIVE),
        "alpha": _Field(_POSITIVE),
        "beta": _Field(_NONNEGATIVE),
        "gamma": _Field(_NONNEGATIVE, 0.0),
    },
    "initial": _initial_fields,
    "phase_field": {
        "epsilon": _Field(_POSITIVE),
        "dt": _Field(_time_step),
        "dt_tol": _Field(_checked(_number, lambda x: 0 < x <= 0.5, "be in (0, 0.5]"), 0.05),
        "box": _Field(_POSITIVE),
        "h_fine": _Field(_POSITIVE),
        "h_interior": _Field(_POSITIVE),
        "h_coarse": _Field(_POSITIVE),
        "buffer": _Field(_POSITIVE, lambda pf: 4.0 * pf["h_fine"]),
        "pressure_tol": _Field(_checked(_number, lambda x: 0 < x < 1, "be in (0, 1)"), 1e-8),
        "pressure_step_tol": _Field(_checked(_number, lambda x: 0 <= x < 1, "be in [0, 1)"),
                                    0.1),
        "ac_tol": _Field(_POSITIVE, 1e-9),
        "coupling": _Field(_one_of(COUPLINGS), "consistent"),
    },
    "output": {
        "t_end": _Field(_POSITIVE),
        "snapshot_every": _Field(_POSITIVE),
    },
    "parametric": {
        "dt": _Field(_POSITIVE),
        "vertices": _Field(_checked(_integer, lambda n: n >= 8, "be >= 8")),
        "h_bulk": _Field(_POSITIVE),
    },
}
# The table each solver needs; the other solver's table is optional (validated if there).
_SOLVER_TABLES = {"phase-field": "phase_field", "parametric": "parametric"}

# (section, key, relation, other key of the same section, why)
_ORDER = [
    ("phase_field", "h_fine", "<=", "h_interior", "the interface band is the finest part of the grid"),
    ("phase_field", "h_interior", "<=", "h_coarse", "the outside is the coarsest part of the grid"),
    ("phase_field", "h_fine", "<", "epsilon", "the interface profile must be resolved"),
]
_RELATIONS = {"<": operator.lt, "<=": operator.le}
