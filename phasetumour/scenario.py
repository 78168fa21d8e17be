"""Scenario files: the TOML document that describes one run.

A scenario names the run, gives the model parameters, the initial shape, the
phase-field discretisation and the output schedule::

    name = "radial-a1-b0.1"
    description = "one line"
    solver = "phase-field"            # or "parametric"
    figure = "f:radial"               # optional: the paper's figure (or section) label
    paper_solvers = ["phase-field", "parametric"]   # optional: the solvers it used there
    figure_times = [0.0, 11.0, 23.0]  # optional: the times the paper's figure shows

    [model]        Q, alpha, beta, gamma (= 0 by default)
    [initial]      shape = "circle" | "ellipse" | "circles" | "polar" | "perturbed-ellipse"
                   and that shape's parameters
    [phase_field]  epsilon, dt, box, h_fine, h_interior, h_coarse  (required only for
                   solver = "phase-field"),
                   buffer, pressure_tol, ac_tol, coupling (optional)
    [output]       t_end, snapshot_every
    [parametric]   dt, vertices, h_bulk      (required only for solver = "parametric")

Validation is table-driven: ``_TOP`` and ``_TABLES`` give each key its converter
(type and range) and default, ``_SHAPES`` the keys of each initial shape, and
``_CHECKS`` the few rules that relate keys to each other. Every failure raises
:class:`ScenarioError` with a one-line message that starts with the dotted key,
e.g. ``model.alpha: must be > 0, got -1.0``.
"""

from __future__ import annotations

import math
import operator
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, NamedTuple

__all__ = [
    "ScenarioError",
    "PhaseFieldConfig",
    "OutputConfig",
    "Scenario",
    "SOLVERS",
    "SHAPES",
    "load_scenario",
    "loads_scenario",
    "list_scenarios",
    "simulation_text",
    "dumps",
]

SOLVERS = ("phase-field", "parametric")
COUPLINGS = ("consistent", "paper")


class ScenarioError(ValueError):
    """A scenario file, string or override is invalid.

    The message is a single line that names the offending key with its section
    (``phase_field.dt: ...``), or the file or override when the problem is there.
    """


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class PhaseFieldConfig:
    """Discretisation of the diffuse-interface scheme (DESIGN.md section 2).

    Attributes
    ----------
    epsilon : float
        Interface width parameter; the profile is ``sin(d/epsilon)`` over ``|d| < pi*epsilon/2``.
    dt : float
        Time step, ``dt < epsilon**2/(beta+gamma)``.
    box : float
        Half-width of the computational square ``D = [-box, box]**2``.
    h_fine, h_interior, h_coarse : float
        Target cell sizes on the interface band, inside (``phi = 1``) and outside (``phi = -1``).
    buffer : float
        Width of the band of fine cells added around ``|phi| < 1``.
    pressure_tol, ac_tol : float
        Relative tolerance of the pressure solve and tolerance of the Allen-Cahn solve.
    coupling : str
        How pressure and curvature enter the diffuse interface: ``"paper"`` (the paper's
        scheme) or ``"consistent"`` (DESIGN.md section 2, the default).
    """

    epsilon: float
    dt: float
    box: float
    h_fine: float
    h_interior: float
    h_coarse: float
    buffer: float
    pressure_tol: float
    ac_tol: float
    coupling: str = "consistent"


@dataclass(frozen=True)
class ParametricConfig:
    """Discretisation of the front-tracking scheme (DESIGN.md section 3).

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
        them when the run reaches the last one; otherwise (a run shortened with
        ``--t-end``, or no times given) it spreads its panels over the stored snapshots.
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


# ------------------------------------------------------------------------ converters
# A converter takes (dotted key, raw value) and returns the clean value or raises.

Converter = Callable[[str, Any], Any]


def _error(key: str, message: str) -> ScenarioError:
    return ScenarioError(f"{key}: {message}")


def _describe(value: Any) -> str:
    """Short one-line description of a raw TOML value, for 'got ...'."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, dict):
        return "a table"
    kind = {str: "string", int: "integer", float: "float", list: "array"}.get(type(value))
    text = repr(value)  # repr keeps it on one line (escapes newlines)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{kind or type(value).__name__} {text}"


def _number(key: str, value: Any) -> float:
    # bool is a subclass of int, but `radius = true` is a mistake, not 1.0
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _error(key, f"must be a number, got {_describe(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise _error(key, f"must be a finite number, got {_describe(value)}")
    return x


def _integer(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _error(key, f"must be an integer, got {_describe(value)}")
    return value


def _string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise _error(key, f"must be a string, got {_describe(value)}")
    return value


def _checked(convert: Converter, test: Callable[[Any], bool], requirement: str) -> Converter:
    """``convert``, then refuse values failing ``test`` with 'must <requirement>, got x'."""

    def checked(key: str, value: Any) -> Any:
        x = convert(key, value)
        if not test(x):
            raise _error(key, f"must {requirement}, got {x!r}")
        return x

    return checked


def _array(*items: Converter, what: str) -> Converter:
    """A fixed-length array whose elements are converted position by position."""

    def convert(key: str, value: Any) -> list:
        if not isinstance(value, list) or len(value) != len(items):
            raise _error(key, f"must be an array {what}, got {_describe(value)}")
        return [item(f"{key}[{i}]", x) for i, (item, x) in enumerate(zip(items, value))]

    return convert


def _list_of(item: Converter, what: str, min_length: int = 0) -> Converter:
    """An array of any length >= ``min_length`` whose elements all go through ``item``."""

    def convert(key: str, value: Any) -> list:
        if not isinstance(value, list):
            raise _error(key, f"must be an array of {what}, got {_describe(value)}")
        if len(value) < min_length:
            raise _error(key, f"must have at least {min_length} element(s), got {len(value)}")
        return [item(f"{key}[{i}]", x) for i, x in enumerate(value)]

    return convert


_POSITIVE = _checked(_number, lambda x: x > 0, "be > 0")
_NONNEGATIVE = _checked(_number, lambda x: x >= 0, "be >= 0")
_POSITIVE_INT = _checked(_integer, lambda n: n > 0, "be a positive integer")
_POINT = _array(_number, _number, what="[x, y] of two numbers")
_SEMI_AXES = _array(_POSITIVE, _POSITIVE, what="[a, b] of two positive numbers")
_NAME_RE = re.compile(r"[A-Za-z0-9._-]+")
_SINGLE_LINE = _checked(_string, lambda s: "\n" not in s and "\r" not in s, "be a single line")


def _one_of(choices: Iterable[str]) -> Converter:
    choices = tuple(choices)
    return _checked(_string, lambda s: s in choices, "be one of " + ", ".join(map(repr, choices)))


# ---------------------------------------------------------------------------- schema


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
        "dt": _Field(_POSITIVE),
        "box": _Field(_POSITIVE),
        "h_fine": _Field(_POSITIVE),
        "h_interior": _Field(_POSITIVE),
        "h_coarse": _Field(_POSITIVE),
        "buffer": _Field(_POSITIVE, lambda pf: 4.0 * pf["h_fine"]),
        "pressure_tol": _Field(_checked(_number, lambda x: 0 < x < 1, "be in (0, 1)"), 1e-8),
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


# ------------------------------------------------------------------------ validation


def _validate_table(section: str, raw: Any, fields: dict) -> dict:
    """Convert the keys of one table (``section == ""``: the top level) by ``fields``."""
    if not isinstance(raw, dict):
        raise _error(section, f"must be a table, got {_describe(raw)}")
    prefix = f"{section}." if section else ""
    # unknown keys first: a misspelt key is more useful to hear about than 'missing'
    for key, value in raw.items():
        if key not in fields:
            kind = "table" if isinstance(value, dict) else "key"
            raise _error(prefix + key, f"unknown {kind}")
    clean: dict = {}
    for key, field in fields.items():
        if key in raw:
            value = raw[key]
        elif field.default is _REQUIRED:
            raise _error(prefix + key, "missing")
        elif callable(field.default):
            value = field.default(clean)
        else:
            value = field.default
        clean[key] = field.convert(prefix + key, value)
    return clean


def _check_order(doc: dict) -> None:
    for section, key, relation, other, why in _ORDER:
        table = doc.get(section)
        if table is None:
            continue
        if not _RELATIONS[relation](table[key], table[other]):
            raise _error(
                f"{section}.{key}",
                f"must be {relation} {other} = {table[other]!r} ({why}), got {table[key]!r}",
            )


def _check_curvature(doc: dict) -> None:
    m = doc["model"]
    if not m["beta"] + m["gamma"] > 0:
        raise _error(
            "model.beta",
            f"beta + gamma must be > 0, got {m['beta']!r} + {m['gamma']!r}: "
            "without it the Allen-Cahn problem has no curvature term",
        )


def _short(bound: float, limit: float) -> str:
    """Fewest significant digits (>= 2) that show ``bound`` without passing ``limit``."""
    for digits in range(2, 18):
        text = f"{bound:.{digits}g}"
        if float(text) == bound or float(text) < limit:
            return text
    return repr(bound)


def _check_dt(doc: dict) -> None:
    # Backward Euler on eps*phi_t = b*eps*Lap(phi) + (b/eps)*phi + ... : the concave
    # part of the double obstacle is implicit, so the step operator is monotone
    # (and the variational inequality uniquely solvable) only for dt < eps^2/b.
    pf, m = doc.get("phase_field"), doc["model"]
    if pf is None:
        return
    bound = pf["epsilon"] ** 2 / (m["beta"] + m["gamma"])
    if not pf["dt"] < bound:
        raise ScenarioError(
            f"phase_field.dt: {pf['dt']!r} >= epsilon^2/(beta+gamma) = {_short(bound, pf['dt'])}; "
            "the Allen-Cahn problem is strictly monotone only when dt < epsilon^2/b"
        )


def _check_circles(doc: dict) -> None:
    init = doc["initial"]
    if init["shape"] == "circles" and len(init["radii"]) != len(init["centers"]):
        raise _error(
            "initial.radii",
            f"must have as many entries as initial.centers ({len(init['centers'])}), "
            f"got {len(init['radii'])}",
        )


def _check_fits(doc: dict) -> None:
    # The initial profile needs the whole band |d| < pi*eps/2 inside D, clear of the
    # boundary cells (the solver stops when the band touches them).
    init, pf = doc["initial"], doc.get("phase_field")
    if pf is None:
        return
    shape = _SHAPES[init["shape"]]
    reach = max(
        abs(c[axis]) + half[axis] for c, half in shape.pieces(init) for axis in (0, 1)
    )
    margin = math.pi * pf["epsilon"] / 2 + pf["h_fine"]
    if reach + margin > pf["box"]:
        raise _error(
            f"initial.{shape.size_key}",
            f"the initial shape ({init['shape']}) reaches {reach:.4g} from the origin in x or y, "
            f"more than phase_field.box - pi*epsilon/2 - h_fine = {pf['box'] - margin:.4g} "
            "(the interface band must fit in the box)",
        )


def _check_paper_solvers(doc: dict) -> None:
    for solver in doc["paper_solvers"]:
        if doc[_SOLVER_TABLES[solver]] is None:
            raise _error("paper_solvers", f"lists {solver!r} but the file has no "
                         f"[{_SOLVER_TABLES[solver]}] table")


_CHECKS = (_check_order, _check_curvature, _check_dt, _check_circles, _check_fits,
           _check_paper_solvers)


def _validate(doc: dict) -> dict:
    """Validate a whole document; return the clean nested dict with defaults filled in."""
    top = {k: v for k, v in doc.items() if k not in _TABLES}
    clean = _validate_table("", top, _TOP)
    optional = set(_SOLVER_TABLES.values()) - {_SOLVER_TABLES[clean["solver"]]}
    for section, spec in _TABLES.items():
        if section not in doc:
            if section in optional:
                clean[section] = None
                continue
            raise _error(section, "missing table")
        raw = doc[section]
        if not isinstance(raw, dict):
            raise _error(section, f"must be a table, got {_describe(raw)}")
        clean[section] = _validate_table(section, raw, spec(raw) if callable(spec) else spec)
    for check in _CHECKS:
        check(clean)
    return clean


# ------------------------------------------------------------------------- overrides

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _parse_value(text: str) -> Any:
    """A TOML value, or the bare string when it is not one (so ``shape=circle`` works)."""
    if "\n" not in text and "\r" not in text:
        try:
            return tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            pass
    return text


def _assign(doc: dict, dotted: str, value: Any, origin: str) -> None:
    parts = dotted.split(".")
    if len(parts) > 2 or not all(_BARE_KEY.fullmatch(p) for p in parts):
        raise ScenarioError(f"{origin}: expected section.key=value or name=value")
    if len(parts) == 1:
        doc[parts[0]] = value
        return
    table = doc.setdefault(parts[0], {})
    if not isinstance(table, dict):
        raise ScenarioError(f"{origin}: {parts[0]} is not a table")
    table[parts[1]] = value


def _apply(doc: dict, overrides: Iterable[str], t_end: float | None) -> None:
    if isinstance(overrides, str):  # a lone string would otherwise iterate by character
        overrides = (overrides,)
    for item in overrides:
        if not isinstance(item, str):
            raise ScenarioError(f"override {item!r}: must be a string section.key=value")
        key, sep, text = item.partition("=")
        origin = f"override {item.strip()!r}"
        if not sep:
            raise ScenarioError(f"{origin}: expected section.key=value or name=value")
        _assign(doc, key.strip(), _parse_value(text.strip()), origin)
    if t_end is not None:
        _assign(doc, "output.t_end", t_end, "t_end")


# ------------------------------------------------------------------------ public API


def loads_scenario(
    text: str,
    overrides: Iterable[str] = (),
    t_end: float | None = None,
    path: str | None = None,
) -> Scenario:
    """Parse, override and validate a scenario given as TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    overrides : iterable of str
        ``section.key=value`` (or ``name=value`` for a top-level key); ``value`` is read
        as a TOML value, or taken as a bare string if it is not one. Overrides may set
        optional keys; unknown keys are still refused.
    t_end : float, optional
        Replaces ``output.t_end``.
    path : str, optional
        Where the text came from, used in messages and stored in the result.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        On bad TOML, a malformed override or an invalid scenario; the message is one line.
    """
    where = path if path is not None else "<string>"
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: invalid TOML: {_one_line(exc)}") from None
    _apply(doc, overrides, t_end)
    clean = _validate(doc)
    return Scenario(
        name=clean["name"],
        description=clean["description"],
        solver=clean["solver"],
        model=clean["model"],
        initial=clean["initial"],
        phase_field=(PhaseFieldConfig(**clean["phase_field"])
                     if clean["phase_field"] is not None else None),
        output=OutputConfig(**clean["output"]),
        text=dumps(doc),
        path=path,
        parametric=(ParametricConfig(**clean["parametric"])
                    if clean["parametric"] is not None else None),
        figure=clean["figure"],
        paper_solvers=tuple(clean["paper_solvers"]),
        figure_times=tuple(clean["figure_times"]),
    )


def load_scenario(
    path: str | Path, overrides: Iterable[str] = (), t_end: float | None = None
) -> Scenario:
    """Read a scenario file, apply overrides and ``t_end``, and validate it.

    See :func:`loads_scenario` for ``overrides`` and ``t_end``. A missing or unreadable
    file raises :class:`ScenarioError` naming the file.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{path}: cannot read scenario file: not UTF-8 text") from None
    return loads_scenario(text, overrides, t_end, path=str(path))


def simulation_text(text: str) -> str:
    """``text`` (a scenario's TOML) without its :data:`PRESENTATION_KEYS`: two runs
    whose simulation texts are equal computed the same thing."""
    doc = tomllib.loads(text)
    return dumps({k: v for k, v in doc.items() if k not in PRESENTATION_KEYS})


def list_scenarios(directory: str | Path) -> list[tuple[str, str, str]]:
    """List the ``*.toml`` scenarios of a directory, sorted by file name.

    Returns
    -------
    list of (path, name, description)
        A file that fails to load is listed under its file stem with description
        ``"INVALID: <message>"``.
    """
    rows = []
    for file in sorted(Path(directory).glob("*.toml"), key=lambda p: p.name):
        try:
            s = load_scenario(file)
            rows.append((str(file), s.name, s.description))
        except ScenarioError as exc:
            rows.append((str(file), file.stem, f"INVALID: {exc}"))
    return rows


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


# ------------------------------------------------------------------------ serializer

_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _quote(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:  # TOML forbids raw control characters
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(k: str) -> str:
    return k if _BARE_KEY.fullmatch(k) else _quote(k)


def _value(v: Any) -> str:
    if isinstance(v, bool):  # before int: bool is an int
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)  # shortest round-tripping form; 'inf'/'nan' are TOML too
    if isinstance(v, str):
        return _quote(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"dumps: cannot write a {type(v).__name__} value")


def dumps(doc: dict) -> str:
    """Write a flat TOML document: top-level values, then one level of tables.

    Enough for scenarios (strings, bools, ints, floats and arrays of them);
    ``tomllib.loads(dumps(doc)) == doc`` for such documents.

    Raises
    ------
    TypeError
        For values TOML scenarios do not use (tables nested in tables, dates, ...).
    """
    lines = [f"{_key(k)} = {_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for name, table in doc.items():
        if isinstance(table, dict):
            lines += ["", f"[{_key(name)}]"]
            lines += [f"{_key(k)} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines).lstrip("\n") + "\n"
