"""Validation of a whole document: each table by the schema, then the few rules that
relate keys to each other (``_CHECKS``)."""

from __future__ import annotations

import math
from typing import Any

from .config import ScenarioError
from .convert import _describe, _error
from .schema import _ORDER, _RELATIONS, _REQUIRED, _SHAPES, _SOLVER_TABLES, _TABLES, _TOP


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
    if pf["dt"] == "auto":
        return  # the stepper keeps every step below the bound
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
