"""Radial regression: the shipped radial scenarios against the exact circle solution.

Q = R0 = 1.5; the radius must stay within 1 % of R(t) over the whole run, and at
t = 0.5 the pressure along the ray y = 0 within 5 % (of max |u|) of u(r) inside the
interface layer.
"""

import numpy as np
import pytest

from phasetumour.core.model import Model, radial_pressure, radial_radius

from shipped import run_in_memory


class FineBandWatch:
    """Count the steps at which a cell of the diffuse interface is not a finest cell."""

    def __init__(self, stepper):
        self.stepper, self.bad_steps, self.steps = stepper, 0, 0

    def start(self, state, n_steps):
        self.step(state)

    def step(self, state):
        band = np.abs(state.phi) < 1.0
        self.bad_steps += bool(np.any(state.grid.level[band] != self.stepper.levels.fine))
        self.steps += 1

    def finish(self, state, reason):
        pass


@pytest.fixture(scope="module", params=["radial-a1-b0.1", "radial-a1-g0.1"])
def radial_run(request):
    result = run_in_memory(request.param, trackers=[FineBandWatch])
    assert result.reason == "done"
    return result.scenario, result.stepper, result.state, result.memory, result.trackers[0]


def test_interface_never_leaves_the_fine_band(radial_run):
    scenario, stepper, state, memory, watch = radial_run
    assert stepper.regrids >= 2  # the grid did follow the growing circle
    assert watch.steps == state.step + 1
    assert watch.bad_steps == 0


def test_radius_follows_exact_solution(radial_run):
    scenario, stepper, state, memory, _ = radial_run
    model = Model(**scenario.model)
    t = memory.column("t")
    exact = radial_radius(t, scenario.initial["radius"], model)
    error = np.abs(memory.column("radius") - exact) / exact
    print(f"{scenario.name}: radius error at t = {t[-1]:g}: {error[-1]:.2e}, max {error.max():.2e}")
    assert t[-1] == pytest.approx(0.5)
    assert error.max() < 0.01


def test_pressure_along_a_ray(radial_run):
    scenario, stepper, state, memory, _ = radial_run
    model = Model(**scenario.model)
    R = radial_radius(state.t, scenario.initial["radius"], model)
    g = state.grid
    r = np.hypot(g.x, g.y)
    ray = (np.abs(g.y) <= g.h / 2) & (g.x > 0) & (r < R - np.pi * stepper.epsilon / 2)
    exact = radial_pressure(r[ray], R, model)
    error = np.abs(state.u[ray] - exact).max() / np.abs(exact).max()
    print(f"{scenario.name}: pressure error along the ray {error:.2e} ({ray.sum()} cells)")
    assert ray.sum() > 30
    # Regression guards just above the measured 3.71e-2 (the paper coupling's O(beta)
    # inconsistency, docs/design.md 3.6) and 2.29e-3 (beta = 0): what docs/accuracy.md quotes.
    assert error < {"radial-a1-b0.1": 0.04, "radial-a1-g0.1": 0.0025}[scenario.name]


@pytest.mark.parametrize("name", ["radial-a0.1-b0.1-consistent", "radial-a0.1-g0.1"])
def test_alpha_small_cases_at_the_papers_epsilon(name):
    """alpha = 0.1 at the paper's epsilon = 0.01 (83k cells), the first 100 steps: the
    velocity u / alpha magnifies the diffuse-interface error in u tenfold, and these are
    the cases the README's table quotes at -0.20 % and -0.21 % at t = 0.5. Measured at
    t = 0.05: -2.8e-4 and -2.6e-4; the bound is a regression guard."""
    result = run_in_memory(name, t_end=0.05)
    assert result.reason == "done"
    model = Model(**result.scenario.model)
    t = result.column("t")
    exact = radial_radius(t, result.scenario.initial["radius"], model)
    error = (result.column("radius") - exact) / exact
    print(f"{name}: radius error at t = {t[-1]:g}: {error[-1]:+.2e}")
    assert np.abs(error).max() < 5e-4
