"""The validated scenario: :class:`Scenario` and the tables it holds, and the one error
every invalid input raises."""

from __future__ import annotations

from dataclasses import dataclass



class ScenarioError(ValueError):
    """A scenario file, string or override is invalid.

    The message is a single line that names the offending key with its section
    (``phase_field.dt: ...``), or the file or override when the problem is there.
    """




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
    dimension : int
        The dimension of space, 2 or 3 (the initial shape is one of that dimension).
    figure_times : tuple of float
        The times the paper's figure shows (increasing), or empty. The gallery shows
        them when the scenario's ``output.t_end`` reaches the last one (a time the run
        stopped before is a blank panel); otherwise, or with no times given, it spreads
        its panels over the stored snapshots.
    model : dict
        Floats ``Q``, ``alpha``, ``beta``, ``gamma`` (gamma filled in).
    initial : dict
        ``shape`` and its parameters, ``center`` filled in; coordinates and sizes as
        floats (lists of floats), mode numbers as ints.
    output : OutputConfig
    settings : dict
        Each registered solver's table (:mod:`phasetumour.core.solvers`) by name, as
        that solver's config, or ``None`` when the file has no such table (it must have
        its own solver's). Each is also an attribute: ``scenario.phase_field``.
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
    output: OutputConfig
    text: str
    settings: dict
    path: str | None = None
    figure: str = ""
    paper_solvers: tuple = ()
    figure_times: tuple = ()
    dimension: int = 2

    def __getattr__(self, name):
        # only called for names that are not fields: a solver's table
        settings = self.__dict__.get("settings", {})
        if name in settings:
            return settings[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
