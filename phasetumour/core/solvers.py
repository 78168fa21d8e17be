"""The solvers the project knows: one registration each, asked by everything else.

A solver is a wing of the project (:mod:`phasetumour.diffuse`, :mod:`parametric`) that
registers a :class:`Solver` when it is imported: its name in scenario files, the table
of its settings with their schema, its stepper, and what the commands, the graphics
and the run checks need to know about it. The scenario loader, ``simulation.prepare``,
the command line, ``paper``, the graphics and the run checks ask :func:`get`; none of
them compares solver names. A new solver (the 3D ones) is one more :class:`Solver` and
one more entry in :data:`WINGS`.

Names of callables are given as ``"module:attribute"`` strings and imported on first
use, so that reading a scenario does not import any solver's numerics.

Every stepper has the interface the time loop, the trackers and the run files use
(:class:`Stepper`).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

__all__ = ["Solver", "Stepper", "WINGS", "get", "names", "register", "solvers"]

#: Modules whose import registers a solver, in the order the command line lists them.
WINGS = ("phasetumour.diffuse", "parametric")


class Stepper(Protocol):
    """What the time loop, the trackers and the run files need of a solver's stepper."""

    dt: float

    def initial_state(self) -> Any:
        """The state at t = 0 (with ``t`` and ``step`` attributes)."""

    def step(self, state) -> None:
        """Advance ``state`` by one step in place (all fields or none)."""

    def diagnostics(self, state) -> dict:
        """One history row: ``t``, ``area``, ``perimeter``, ``radius``,
        ``curvature_integral``, ``mass_rhs`` and any solver-specific columns."""

    def snapshot(self, state) -> dict:
        """The arrays of one snapshot of the run file."""

    # Optional, for ``run --resume`` (phasetumour.core.resume): ``checkpoint(state)``
    # returns (arrays, attributes) of what the next step depends on besides the
    # snapshot, and ``restore(t, step, snapshot_arrays, arrays, attributes)`` the state
    # they describe, the stepper made as it was then. A stepper without them runs and
    # writes files, but its runs cannot be resumed.


def _resolve(name: str):
    module, _, attribute = name.partition(":")
    return getattr(importlib.import_module(module), attribute)


@dataclass(frozen=True)
class Solver:
    """One registered solver.

    Attributes
    ----------
    name : str
        Its name in scenario files (``solver = "..."``) and on the command line.
    table : str
        The scenario table of its settings (required when it is the file's solver,
        validated when present).
    settings : dict
        The schema of that table: key -> ``phasetumour.scenario.schema.Field``.
    config : type
        Built from the validated table as ``config(**table)``.
    stepper : str
        ``"module:Class"``, called as ``Class(model, shape, config)``.
    bench : str
        ``"module:function"`` behind ``bench --solver NAME``.
    quick : str
        ``"module:function"``: ``function(scenario)`` gives the ``--set`` overrides of
        ``paper --quick`` for the solver's table.
    relations : tuple
        ``(key, "<" or "<=", other key, why)`` between keys of its table.
    checks : tuple
        Functions of the whole clean document that raise ``ScenarioError``.
    drawn : tuple of str
        Snapshot fields to draw, each in its own row of panels; the last one goes under
        the other solver's interface in a comparison.
    domain : callable or None
        ``domain(config)``: the half-width of the square it computes on, or ``None``
        when the domain follows the front.
    colour : str
        Its line colour in the gallery.
    warnings : str or None
        ``"module:function"``: ``function(scenario, history)`` gives one-line warnings
        about a finished run.
    bench_plot : bool
        Whether its bench draws ``--plot``.
    dimensions : tuple of int
        The dimensions of space it runs in (a scenario's ``dimension``).
    meshes : tuple
        How its snapshots appear in the XDMF beside each run file:
        :class:`phasetumour.core.xdmf.Cells` and :class:`~phasetumour.core.xdmf.Polygon`
        entries naming snapshot fields (none: no XDMF).
    """

    name: str
    table: str
    settings: dict
    config: type
    stepper: str
    bench: str
    quick: str
    relations: tuple = ()
    checks: tuple = ()
    drawn: tuple = ("u",)
    domain: Callable | None = None
    colour: str = "k"
    warnings: str | None = None
    bench_plot: bool = False
    meshes: tuple = ()
    dimensions: tuple = (2,)
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def _callable(self, attribute):
        if attribute not in self._cache:
            self._cache[attribute] = _resolve(getattr(self, attribute))
        return self._cache[attribute]

    def make_stepper(self, model, shape, config) -> Stepper:
        """The solver's stepper for a model, an initial shape and its settings."""
        return self._callable("stepper")(model, shape, config)

    def run_bench(self, **options) -> int:
        return self._callable("bench")(**options)

    def quick_overrides(self, scenario) -> list:
        return self._callable("quick")(scenario)

    def run_warnings(self, scenario, history) -> list:
        if self.warnings is None:
            return []
        return self._callable("warnings")(scenario, history)

    def domain_of(self, scenario):
        """Half-width of the computational square of a scenario run by this solver."""
        settings = scenario.settings.get(self.table)
        return None if self.domain is None or settings is None else self.domain(settings)


_REGISTRY: dict[str, Solver] = {}


def register(solver: Solver) -> Solver:
    """Add ``solver``; a second solver of the same name or table, or a table the
    scenario itself uses, is an error."""
    from ..scenario.schema import _TABLES, _TOP

    if solver.table in _TABLES or solver.table in _TOP:
        raise ValueError(f"solver {solver.name!r}: [{solver.table}] is a table of every "
                         "scenario, not a solver's")
    for other in _REGISTRY.values():
        if other.name == solver.name or other.table == solver.table:
            raise ValueError(f"solver {solver.name!r} (table [{solver.table}]) clashes "
                             f"with {other.name!r} (table [{other.table}])")
    _REGISTRY[solver.name] = solver
    return solver


def _wing_rank(solver: Solver) -> int:
    """Position in :data:`WINGS` of the wing whose module holds the solver's stepper."""
    module = solver.stepper.partition(":")[0]
    for rank, wing in enumerate(WINGS):
        if module == wing or module.startswith(wing + "."):
            return rank
    return len(WINGS)


def solvers() -> dict[str, Solver]:
    """Every registered solver by name, in the order of :data:`WINGS` whatever the order
    of the imports (the wings are imported on first use)."""
    for wing in WINGS:
        importlib.import_module(wing)
    ordered = sorted(enumerate(_REGISTRY.values()), key=lambda e: (_wing_rank(e[1]), e[0]))
    return {solver.name: solver for _, solver in ordered}


def names() -> tuple[str, ...]:
    return tuple(solvers())


def get(name: str) -> Solver:
    """The solver called ``name``; ``KeyError`` naming the known ones otherwise."""
    known = solvers()
    if name not in known:
        raise KeyError(f"unknown solver {name!r}; known: {', '.join(known)}")
    return known[name]
