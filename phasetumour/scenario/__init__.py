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
                   buffer, dt_tol, pressure_tol, pressure_step_tol, ac_tol,
                   coupling (optional)
    [output]       t_end, snapshot_every
    [parametric]   dt, vertices, h_bulk      (required only for solver = "parametric")

Validation is table-driven: ``_TOP`` and ``_TABLES`` give each key its converter
(type and range) and default, ``SHAPE_TABLE`` the keys of each initial shape, each
solver the keys of its own table (:mod:`phasetumour.core.solvers`), and
``_CHECKS`` the few rules that relate keys to each other. Every failure raises
:class:`ScenarioError` with a one-line message that starts with the dotted key,
e.g. ``model.alpha: must be > 0, got -1.0``.

The modules follow the path of a file: :mod:`.load` reads it and applies overrides,
:mod:`.validate` checks it against :mod:`.schema` (built from the converters of
:mod:`.convert`), :mod:`.config` holds the result, and :mod:`.writer` writes a document
back as TOML.
"""

from .config import OutputConfig, Scenario, ScenarioError
from .load import list_scenarios, load_scenario, loads_scenario, simulation_text
from .schema import PRESENTATION_KEYS, SHAPES
from .writer import dumps

__all__ = [
    "ScenarioError",
    "OutputConfig",
    "Scenario",
    "SHAPES",
    "PRESENTATION_KEYS",
    "load_scenario",
    "loads_scenario",
    "list_scenarios",
    "simulation_text",
    "dumps",
]
