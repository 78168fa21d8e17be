"""Reading scenarios: parse the TOML, apply ``--set`` overrides and ``--t-end``, validate,
and build the :class:`Scenario`."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Iterable

from ..core.solvers import solvers
from .config import OutputConfig, Scenario, ScenarioError
from .schema import _TOP, PRESENTATION_KEYS
from .validate import _validate
from .writer import _BARE_KEY, dumps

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
        try:
            # bytes that are not UTF-8 on a command line arrive as lone surrogates, which
            # no run file can store (h5py failed after truncating the file)
            item.encode("utf-8")
        except UnicodeEncodeError:
            raise ScenarioError(f"{origin}: not UTF-8 text") from None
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
        output=OutputConfig(**clean["output"]),
        text=dumps(doc),
        settings={s.table: None if clean[s.table] is None else s.config(**clean[s.table])
                  for s in solvers().values()},
        path=path,
        figure=clean["figure"],
        paper_solvers=tuple(clean["paper_solvers"]),
        figure_times=tuple(clean["figure_times"]),
        dimension=clean["dimension"],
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
    except (UnicodeEncodeError, ValueError):
        # a name the file system cannot hold: a lone surrogate (found by fuzzing), a NUL
        raise ScenarioError(f"{str(path)!r}: not a file name") from None
    return loads_scenario(text, overrides, t_end, path=str(path))


def simulation_text(text: str) -> str:
    """``text`` (a scenario's TOML) without its :data:`PRESENTATION_KEYS` and without the
    table of the solver it does not use: two runs whose simulation texts are equal
    computed the same thing."""
    doc = tomllib.loads(text)
    solver = doc.get("solver", _TOP["solver"].default)
    unused = {s.table for name, s in solvers().items() if name != solver}
    return dumps({k: v for k, v in doc.items()
                  if k not in PRESENTATION_KEYS and k not in unused})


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
