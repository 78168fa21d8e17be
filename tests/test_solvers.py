"""The solver registry: a new solver is one registration.

A toy solver that integrates the radial ODE of the model (a circle stays a circle:
R' = Q - R/2 - gamma/R, ``reqn``) by the classical Runge-Kutta method is registered in
the test, and then the scenario loader, ``run``, ``show`` and ``bench`` take it with no
other change; its final radius is checked against the exact solution.
"""

from dataclasses import dataclass
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from phasetumour.commands.cli import main
from phasetumour.core import solvers
from phasetumour.core.model import Model, mass_balance_rhs, radial_radius
from phasetumour.scenario import ScenarioError, loads_scenario
from phasetumour.scenario.convert import POSITIVE
from phasetumour.scenario.schema import Field


@dataclass(frozen=True)
class OdeConfig:
    dt: float


class RadialOdeStepper:
    """The circle's radius by RK4; a circle of that radius as the snapshot."""

    def __init__(self, model, shape, config):
        self.model, self.dt = model, config.dt
        self.R0 = float(shape.radius)

    def _rate(self, R):
        m = self.model
        return m.Q - R / 2 - m.gamma / R

    def initial_state(self):
        return SimpleNamespace(t=0.0, step=0, R=self.R0)

    def step(self, state):
        f, R, h = self._rate, state.R, self.dt
        k1 = f(R)
        k2 = f(R + h / 2 * k1)
        k3 = f(R + h / 2 * k2)
        k4 = f(R + h * k3)
        state.R = R + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        state.step += 1
        state.t = state.step * h

    def diagnostics(self, state):
        area, perimeter = np.pi * state.R**2, 2 * np.pi * state.R
        return {"t": state.t, "area": area, "perimeter": perimeter, "radius": state.R,
                "curvature_integral": -2 * np.pi,
                "mass_rhs": mass_balance_rhs(area, perimeter, self.model, -2 * np.pi)}

    def snapshot(self, state):
        theta = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        return {"X": state.R * np.column_stack([np.cos(theta), np.sin(theta)])}


def bench(json_output=False, t_end=None, quiet=False):
    print("radial-ode: nothing to time")
    return 0


TOY = solvers.Solver(
    name="radial-ode", table="radial_ode", settings={"dt": Field(POSITIVE)},
    config=OdeConfig, stepper=f"{__name__}:RadialOdeStepper", bench=f"{__name__}:bench",
    quick=f"{__name__}:bench")

SCENARIO = """
name = "toy"
description = "a circle by its ODE"
solver = "radial-ode"

[model]
Q = 1.5
alpha = 1.0
beta = 0.0
gamma = 0.1

[initial]
shape = "circle"
radius = 1.5

[output]
t_end = 0.5
snapshot_every = 0.25

[radial_ode]
dt = 0.01
"""


@pytest.fixture
def toy(monkeypatch):
    solvers.solvers()  # the shipped wings first
    monkeypatch.setattr(solvers, "_REGISTRY", dict(solvers._REGISTRY))
    solvers.register(TOY)
    return TOY


def test_the_shipped_solvers_are_registered_with_their_tables():
    # in the order of WINGS whatever was imported first (parametric is, in most files)
    import parametric.settings  # noqa: F401

    known = solvers.solvers()
    assert {name: s.table for name, s in known.items()} == {
        "phase-field": "phase_field", "parametric": "parametric"}
    with pytest.raises(KeyError, match="known: phase-field, parametric"):
        solvers.get("nope")


def test_a_second_solver_with_a_taken_name_or_table_is_refused(toy):
    with pytest.raises(ValueError, match="table of every scenario"):
        solvers.register(solvers.Solver(**{**TOY.__dict__, "name": "other", "table": "model",
                                            "_cache": {}}))
    for clash in ({"name": "radial-ode", "table": "other"},
                  {"name": "other", "table": "phase_field"}):
        with pytest.raises(ValueError, match="clashes with"):
            solvers.register(solvers.Solver(**{**TOY.__dict__, **clash, "_cache": {}}))


def test_one_registration_makes_a_solver_loadable_runnable_and_showable(toy, tmp_path, capsys):
    scenario = loads_scenario(SCENARIO)
    assert scenario.radial_ode == OdeConfig(0.01) and scenario.phase_field is None
    with pytest.raises(ScenarioError, match="radial_ode.dt: must be > 0"):
        loads_scenario(SCENARIO.replace("dt = 0.01", "dt = -1"))
    with pytest.raises(ScenarioError, match="^radial_ode: missing table"):
        loads_scenario(SCENARIO.replace("[radial_ode]\ndt = 0.01", ""))

    path = tmp_path / "toy.toml"
    path.write_text(SCENARIO)
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 0
    with h5py.File(tmp_path / "toy.h5", "r") as f:
        assert f.attrs["solver"] == "radial-ode"
        t, R = f["history/t"][()], f["history/radius"][()]
        assert len(f["snapshots"]) == 3
    exact = radial_radius(t, 1.5, Model(**scenario.model))
    # RK4 at dt = 0.01: the error is far below 1e-8
    assert np.max(np.abs(R - exact)) < 1e-8
    capsys.readouterr()
    assert main(["show", str(tmp_path / "toy.h5")]) == 0
    assert "solver radial-ode" in capsys.readouterr().out
    assert main(["bench", "--solver", "radial-ode"]) == 0
    assert "nothing to time" in capsys.readouterr().out
