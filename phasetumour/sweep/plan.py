r"""A sweep file, checked and expanded into the runs of its Cartesian product.

::

    base = "../ellipse-a1-b0.1.toml"   # relative to this file, or a shipped scenario's name
    name = "ab-plane"                  # optional: the sweep's name (default: the file's stem)
    prefix = "ellipse"                 # optional: begins every run's name (default: the
                                       #   base scenario's name)
    description = "one line"           # optional

    [axes]                             # dotted scenario keys, each a list or a range
    "model.alpha" = [0.1, 0.3, 1.0]
    "model.beta" = {start = 0.1, stop = 1.0, num = 5, log = true}   # geometric
    solver = ["phase-field", "parametric"]

    [set]                              # optional: fixed overrides of every run
    "output.t_end" = 1.0

Keys may be quoted (``"model.alpha"``) or written as TOML dotted keys (``model.alpha``,
or a table ``[axes.model]``). A range ``{start, stop, num}`` is ``num`` values from
``start`` to ``stop`` inclusive, linear, or geometric with ``log = true``.

Each run is named after its values: the prefix, then per axis ``_KEY-VALUE``
with KEY the last part of the dotted key (the whole key where two axes share a last
part) and lists joined by ``x``, e.g. ``ellipse-a1-b0.1_alpha-0.1_beta-1``; the name is
also the run's scenario name, so it keeps to the scenario names' alphabet
``[A-Za-z0-9._-]``.

Everything is checked before anything runs: a malformed file or axis raises
:class:`~phasetumour.core.errors.UserError` naming the key; a scenario the runs' values
make invalid names ``[set]`` when every run and the base with ``[set]`` alone are
refused, else an axis value that every run having it is refused with, else the run.
"""

import itertools
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import UserError
from ..core.paths import scenario_path
from ..scenario import ScenarioError, dumps, load_scenario

__all__ = ["Sweep", "SweepRun", "load_sweep", "toml_value"]

_TOP = {"base", "name", "prefix", "description", "axes", "set"}
_RANGE = {"start", "stop", "num", "log"}
# a key keeps its underscores (semi_axes); a value may not hold one, which separates axes
_UNSAFE = re.compile(r"[^A-Za-z0-9.-]+")
_UNSAFE_KEY = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass
class SweepRun:
    """One run of a sweep: its name, its axis values (dotted key -> value), the validated
    scenario and its run file."""

    name: str
    values: dict
    scenario: object
    path: Path


@dataclass
class Sweep:
    """A checked sweep file and its runs, in the order of the product (last axis fastest)."""

    path: Path
    name: str
    description: str
    base: Path
    axes: dict
    fixed: dict
    runs: list


def toml_value(value):
    """``value`` as the TOML text of a ``--set`` override."""
    return dumps({"v": value}).partition("=")[2].strip()


def _flatten(table, where, leaf):
    """``{dotted key: value}`` of a possibly nested TOML table; ``leaf(value)`` says
    whether a table is a value (a range) rather than a level of keys."""
    flat = {}
    for key, value in table.items():
        dotted = f"{where}.{key}" if where else key
        if isinstance(value, dict) and not leaf(value):
            flat |= _flatten(value, dotted, leaf)
        else:
            flat[dotted] = value
    return flat


def _axis_values(origin, spec):
    if isinstance(spec, list):
        if not spec:
            raise UserError(f"{origin}: an empty list of values")
        values = spec
    elif isinstance(spec, dict):
        unknown = sorted(set(spec) - _RANGE)
        if unknown:
            raise UserError(f"{origin}: unknown range key {unknown[0]!r} (a range has "
                            "start, stop, num and optional log)")
        missing = [k for k in ("start", "stop", "num") if k not in spec]
        if missing:
            raise UserError(f"{origin}: a range needs {', '.join(missing)}")
        start, stop, num, log = spec["start"], spec["stop"], spec["num"], spec.get("log", False)
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                   and np.isfinite(v) for v in (start, stop)):
            raise UserError(f"{origin}: start and stop must be finite numbers")
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            raise UserError(f"{origin}: num must be an integer >= 1, got {num!r}")
        if not isinstance(log, bool):
            raise UserError(f"{origin}: log must be true or false, got {log!r}")
        if log and not (start > 0 and stop > 0):
            raise UserError(f"{origin}: a geometric range (log = true) needs start and "
                            "stop > 0")
        points = (np.geomspace if log else np.linspace)(start, stop, num)
        # 12 digits: the ends exactly as written, and names that do not show round-off
        values = [float(f"{v:.12g}") for v in points]
    else:
        raise UserError(f"{origin}: expected a list of values or a range "
                        f"{{start, stop, num[, log]}}, got {spec!r}")
    for value in values:
        _check_value(origin, value)
    if len({toml_value(v) for v in values}) != len(values):
        raise UserError(f"{origin}: a value is repeated")
    return values


def _check_value(origin, value):
    """A scenario value is a string, a boolean, a number or a list of them."""
    try:
        # a table would be written as one, and a date or a table in a list not at all
        ok = not isinstance(value, dict) and bool(toml_value(value))
    except TypeError:
        ok = False
    if not ok:
        raise UserError(f"{origin}: {value!r} is not a scenario value (a string, number, "
                        "boolean or list of them)")


def _format(value, digits):
    if isinstance(value, list):
        return "x".join(_format(v, digits) for v in value)
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        # repr: the shortest text that gives the value back
        text = repr(value) if digits is None else f"{value:.{digits}g}"
        return text.replace("+", "")
    return str(value)


def _names(base_name, axes, combinations):
    """The run names of ``combinations``, each value shown to as few digits as keep
    them apart (6 significant digits, else the shortest text that gives it back)."""
    last = [key.rpartition(".")[2] for key in axes]
    labels = [part if last.count(part) == 1 else key for key, part in zip(axes, last)]
    for digits in (6, None):
        names = [base_name + "".join(f"_{_UNSAFE_KEY.sub('-', label)}-"
                                     f"{_UNSAFE.sub('-', _format(v, digits))}"
                                     for label, v in zip(labels, combo))
                 for combo in combinations]
        if len(set(names)) == len(names):
            return names
    raise UserError("two runs of the sweep would have the same name: " +
                    next(n for n in names if names.count(n) > 1))


def _base_path(sweep_path, base):
    if not isinstance(base, str) or not base:
        raise UserError(f"{sweep_path}: base: expected the path or name of a scenario")
    relative = sweep_path.parent / base
    path = relative if relative.exists() else scenario_path(base)
    if not path.is_file():
        raise UserError(f"{sweep_path}: base: no scenario file {relative} nor a shipped "
                        f"scenario {base!r}")
    return path


def load_sweep(path, out):
    """Read, check and expand the sweep file ``path``; run files go to ``out/runs``.

    Raises
    ------
    UserError
        One line naming the file and the key, value or run at fault.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise UserError(f"{path}: cannot read sweep file: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UserError(f"{path}: invalid TOML: {exc}") from None
    unknown = sorted(set(doc) - _TOP)
    if unknown:
        raise UserError(f"{path}: {unknown[0]}: unknown key (a sweep file has "
                        f"{', '.join(sorted(_TOP))})")
    base = _base_path(path, doc.get("base"))
    name = doc.get("name", path.stem)
    for key, value in (("name", name), ("prefix", doc.get("prefix", "x"))):
        if not isinstance(value, str) or not re.fullmatch(r"[A-Za-z0-9._-]+", value):
            raise UserError(f"{path}: {key}: must match [A-Za-z0-9._-]+, got {value!r}")
    if not isinstance(doc.get("axes"), dict) or not doc["axes"]:
        raise UserError(f"{path}: axes: a sweep needs a table [axes] of at least one key")
    if not isinstance(doc.get("set", {}), dict):
        raise UserError(f"{path}: set: expected a table of scenario keys")
    axes = {key: _axis_values(f"{path}: axes.{key}", spec) for key, spec in
            _flatten(doc["axes"], "", lambda t: "start" in t or set(t) <= _RANGE).items()}
    fixed = _flatten(doc.get("set", {}), "", lambda t: False)
    for key, value in fixed.items():
        _check_value(f"{path}: set.{key}", value)
    if "name" in axes or "name" in fixed:
        raise UserError(f"{path}: name: the runs are named by the sweep, not by [axes] or [set]")
    both = sorted(set(axes) & set(fixed))
    if both:
        raise UserError(f"{path}: {both[0]}: given in both [axes] and [set]")
    fixed_overrides = [f"{k}={toml_value(v)}" for k, v in fixed.items()]
    combinations = list(itertools.product(*axes.values()))
    names = _names(doc.get("prefix", _base_name(path, base)), axes, combinations)
    folder = Path(out) / "runs"
    runs, failures = [], {}
    for k, (run_name, combo) in enumerate(zip(names, combinations)):
        values = dict(zip(axes, combo))
        overrides = fixed_overrides + [f"{key}={toml_value(v)}" for key, v in values.items()]
        try:
            scenario = load_scenario(base, overrides=overrides + [f"name={run_name}"])
        except ScenarioError as exc:
            failures[k] = str(exc)
            continue
        runs.append(SweepRun(run_name, values, scenario, folder / f"{run_name}.h5"))
    if failures:
        _blame(path, base, fixed_overrides, axes, combinations, names, failures)
    return Sweep(path, name, str(doc.get("description", "")), base, axes, fixed, runs)


def _base_name(path, base):
    """The ``name`` of the base scenario file (its stem if it has none), read before the
    sweep's overrides make it a valid scenario."""
    try:
        doc = tomllib.loads(Path(base).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UserError(f"{path}: base: {base}: cannot read scenario file: {exc}") from None
    name = doc.get("name", Path(base).stem)
    return name if isinstance(name, str) else Path(base).stem


def _blame(path, base, fixed_overrides, axes, combinations, names, failures):
    """Raise the :class:`UserError` of refused runs (``failures``: index -> message).

    The fault is [set] when every run is refused and so is the base scenario with [set]
    alone; else the first axis value every run that has it is refused with; else the
    combination, named by its run.
    """
    if len(failures) == len(combinations):
        try:
            load_scenario(base, overrides=fixed_overrides)
        except ScenarioError as exc:
            raise UserError(f"{path}: set: {exc}") from None
    for a, (key, values) in enumerate(axes.items()):
        for value in values:
            having = [k for k, combo in enumerate(combinations) if combo[a] == value]
            if all(k in failures for k in having):
                raise UserError(f"{path}: axes.{key} = {toml_value(value)}: "
                                f"{failures[having[0]]}")
    first = min(failures)
    raise UserError(f"{path}: run {names[first]}: {failures[first]}")
