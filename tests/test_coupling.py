"""The two curvature couplings against exact facts (DESIGN.md §2).

The paper's coupling misses the radial solution by several per cent when beta = O(1);
the consistent one must not, and it must conserve mass to the sharp-interface balance.
"""

from pathlib import Path

import numpy as np
import pytest

from phasetumour.model import Model, radial_radius
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare
from phasetumour.timeloop import run
from phasetumour.trackers import MemoryTracker

RUNS = Path(__file__).resolve().parent.parent / "runs"


def history(name, t_end=None):
    scenario = load_scenario(RUNS / f"{name}.toml", t_end=t_end)
    job = prepare(scenario)
    memory = MemoryTracker(job.stepper)
    state, reason = run(job.stepper, scenario.output.t_end, [memory], state=job.state)
    assert reason == "done"
    return scenario, memory


def radius_error(name):
    scenario, memory = history(name)
    exact = radial_radius(memory.column("t")[-1], scenario.initial["radius"],
                          Model(**scenario.model))
    error = (memory.column("radius")[-1] - exact) / exact
    print(f"{name} ({scenario.phase_field.coupling}): radius error at t = 0.5 {error:+.2e}")
    return error


def test_alpha_beta_one_consistent_beats_paper():
    assert abs(radius_error("radial-a1-b1-consistent")) < 0.005
    assert abs(radius_error("radial-a1-b1")) > 0.02


def test_alpha_one_beta_small_consistent():
    assert abs(radius_error("radial-a1-b0.1-consistent")) < 0.005


def test_mass_balance_of_an_ellipse_without_curvature_in_the_robin_condition():
    scenario, memory = history("ellipse-a1-g0.1", t_end=0.5)
    assert scenario.model["beta"] == 0 and scenario.model["gamma"] > 0
    t = memory.column("t")
    late = t >= 0.1
    residual = np.abs(memory.column("mass_residual")[late])
    rhs = np.abs(memory.column("mass_rhs")[late])
    relative = residual.mean() / rhs.mean()
    print(f"ellipse-a1-g0.1: mean relative mass residual over [0.1, 0.5] {relative:.2e}")
    assert np.all(memory.column("curvature_integral") == pytest.approx(-2 * np.pi))
    assert relative < 0.02
