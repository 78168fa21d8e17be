"""Radial regression: the shipped radial scenarios against the exact circle solution.

Q = R0 = 1.5; the radius must stay within 1 % of R(t) over the whole run, and at
t = 0.5 the pressure along the ray y = 0 within 5 % (of max |u|) of u(r) inside the
interface layer.
"""

from pathlib import Path

import numpy as np
import pytest

from phasetumour.model import Model, radial_pressure, radial_radius
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare
from phasetumour.timeloop import run
from phasetumour.trackers import MemoryTracker

RUNS = Path(__file__).resolve().parent.parent / "runs"


@pytest.fixture(scope="module", params=["radial-a1-b0.1", "radial-a1-g0.1"])
def radial_run(request):
    scenario = load_scenario(RUNS / f"{request.param}.toml")
    job = prepare(scenario)
    memory = MemoryTracker(job.stepper)
    state, reason = run(job.stepper, scenario.output.t_end, [memory], state=job.state)
    assert reason == "done"
    return scenario, job.stepper, state, memory


def test_radius_follows_exact_solution(radial_run):
    scenario, stepper, state, memory = radial_run
    model = Model(**scenario.model)
    t = memory.column("t")
    exact = radial_radius(t, scenario.initial["radius"], model)
    error = np.abs(memory.column("radius") - exact) / exact
    print(f"{scenario.name}: radius error at t = {t[-1]:g}: {error[-1]:.2e}, max {error.max():.2e}")
    assert t[-1] == pytest.approx(0.5)
    assert error.max() < 0.01


def test_pressure_along_a_ray(radial_run):
    scenario, stepper, state, memory = radial_run
    model = Model(**scenario.model)
    R = radial_radius(state.t, scenario.initial["radius"], model)
    g = state.grid
    r = np.hypot(g.x, g.y)
    ray = (np.abs(g.y) <= g.h / 2) & (g.x > 0) & (r < R - np.pi * stepper.epsilon / 2)
    exact = radial_pressure(r[ray], R, model)
    error = np.abs(state.u[ray] - exact).max() / np.abs(exact).max()
    print(f"{scenario.name}: pressure error along the ray {error:.2e} ({ray.sum()} cells)")
    assert ray.sum() > 30
    assert error < 0.05
