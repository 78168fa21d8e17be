"""Validation of a whole document: each table by the schema, then the few rules that
relate keys to each other (``_CHECKS``)."""

from __future__ import annotations

from typing import Any

from ..core.solvers import solvers
from .convert import describe, scenario_error
from .schema import (_RELATIONS, _TABLES, _TOP, MAX_SNAPSHOTS, MAX_STEPS, REQUIRED,
                     SHAPE_TABLE, shapes_of)
from .writer import _key


def _validate_table(section: str, raw: Any, fields: dict) -> dict:
    """Convert the keys of one table (``section == ""``: the top level) by ``fields``."""
    if not isinstance(raw, dict):
        raise scenario_error(section, f"must be a table, got {describe(raw)}")
    prefix = f"{section}." if section else ""
    # the keys of [initial] are those of its shape: say which shape
    shape = raw.get("shape") if section == "initial" else None
    # unknown keys first: a misspelt key is more useful to hear about than 'missing'
    for key, value in raw.items():
        if key not in fields:
            kind = "table" if isinstance(value, dict) else "key"
            where = f" for shape = {shape!r}" if shape else ""
            # quoted as in TOML when not bare, so that a key with a newline stays one line
            raise scenario_error(prefix + _key(key), f"unknown {kind}{where}")
    clean: dict = {}
    for key, field in fields.items():
        if key in raw:
            value = raw[key]
        elif field.default is REQUIRED:
            needs = f" (shape = {shape!r} needs it)" if shape else ""
            raise scenario_error(prefix + key, f"missing{needs}")
        elif callable(field.default):
            value = field.default(clean)
        else:
            value = field.default
        clean[key] = field.convert(prefix + key, value)
    return clean


def _check_order(doc: dict) -> None:
    for solver in solvers().values():
        table = doc.get(solver.table)
        if table is None:
            continue
        for key, relation, other, why in solver.relations:
            if not _RELATIONS[relation](table[key], table[other]):
                raise scenario_error(
                    f"{solver.table}.{key}",
                    f"must be {relation} {other} = {table[other]!r} ({why}), "
                    f"got {table[key]!r}",
                )


def _check_curvature(doc: dict) -> None:
    m = doc["model"]
    if not m["beta"] + m["gamma"] > 0:
        raise scenario_error(
            "model.beta",
            f"beta + gamma must be > 0, got {m['beta']!r} + {m['gamma']!r}: "
            "without it the Allen-Cahn problem has no curvature term",
        )


def _check_shape_dimension(dim: int, initial: Any) -> None:
    """Refuse a shape of the other dimension before its keys are read: a 3D file whose
    shape says "ellipse" is wrong in its shape, not in its three semi-axes."""
    shape = initial.get("shape") if isinstance(initial, dict) else None
    if not isinstance(shape, str) or shape not in SHAPE_TABLE:
        return  # the table's own validation says what is wrong
    if SHAPE_TABLE[shape].dimension != dim:
        given = "" if dim == 3 else " (the default)"
        raise scenario_error(
            "initial.shape",
            f"{shape!r} is a {SHAPE_TABLE[shape].dimension}D shape but dimension = {dim}"
            f"{given}, which takes " + ", ".join(map(repr, shapes_of(dim))))


def _check_dimension(doc: dict) -> None:
    dim = doc["dimension"]
    known = solvers()
    for key, names in (("solver", [doc["solver"]]), ("paper_solvers", doc["paper_solvers"])):
        for name in names:
            if dim not in known[name].dimensions:
                able = [n for n, s in known.items() if dim in s.dimensions]
                raise scenario_error(
                    key, f"the {name!r} solver does not run in {dim}D; dimension = {dim} "
                    "needs " + ", ".join(map(repr, able)))


def _check_circles(doc: dict) -> None:
    init = doc["initial"]
    if init["shape"] in ("circles", "spheres") and len(init["radii"]) != len(init["centers"]):
        raise scenario_error(
            "initial.radii",
            f"must have as many entries as initial.centers ({len(init['centers'])}), "
            f"got {len(init['radii'])}",
        )


def _check_paper_solvers(doc: dict) -> None:
    known = solvers()
    for name in doc["paper_solvers"]:
        if doc[known[name].table] is None:
            raise scenario_error("paper_solvers", f"lists {name!r} but the file has no "
                                 f"[{known[name].table}] table")


def _check_snapshots(doc: dict) -> None:
    out = doc["output"]
    count = out["t_end"] / out["snapshot_every"]
    if not count <= MAX_SNAPSHOTS:
        raise scenario_error(
            "output.snapshot_every",
            f"output.t_end / snapshot_every = {out['t_end']!r} / {out['snapshot_every']!r} "
            f"= {count:.3g} snapshot times, more than {MAX_SNAPSHOTS:.0e}",
        )


def check_steps(doc: dict, table: str) -> None:
    """Refuse a fixed step ``doc[table]["dt"]`` that needs more than :data:`MAX_STEPS`
    steps to ``output.t_end`` (for the solvers' own checks)."""
    settings = doc.get(table)
    if settings is None or not isinstance(settings["dt"], float):  # absent, or "auto"
        return
    steps = doc["output"]["t_end"] / settings["dt"]
    if not steps <= MAX_STEPS:
        raise scenario_error(
            f"{table}.dt",
            f"output.t_end / dt = {doc['output']['t_end']!r} / {settings['dt']!r} = "
            f"{steps:.3g} steps, more than {MAX_STEPS:.0e}",
        )


_CHECKS = (_check_dimension, _check_order, _check_curvature, _check_circles, _check_paper_solvers,
           _check_snapshots)


def _tables() -> dict:
    """Every table: the model and the shape, each solver's, then the output."""
    tables = {k: v for k, v in _TABLES.items() if k != "output"}
    tables.update({solver.table: solver.settings for solver in solvers().values()})
    tables["output"] = _TABLES["output"]
    return tables


def _validate(doc: dict) -> dict:
    """Validate a whole document; return the clean nested dict with defaults filled in."""
    tables = _tables()
    top = {k: v for k, v in doc.items() if k not in tables}
    clean = _validate_table("", top, _TOP)
    _check_shape_dimension(clean["dimension"], doc.get("initial"))
    known = solvers()
    tables_of = {s.table for s in known.values()}  # the solvers' tables
    optional = tables_of - {known[clean["solver"]].table}
    for section, spec in tables.items():
        if section not in doc:
            if section in optional:
                clean[section] = None
                continue
            needs = ""
            if section in tables_of:
                needs = f" (solver = {clean['solver']!r} needs it)"
            raise scenario_error(section, f"missing table{needs}")
        raw = doc[section]
        if not isinstance(raw, dict):
            raise scenario_error(section, f"must be a table, got {describe(raw)}")
        clean[section] = _validate_table(section, raw, spec(raw) if callable(spec) else spec)
    for check in (*_CHECKS, *(c for s in known.values() for c in s.checks)):
        check(clean)
    return clean
