"""The automatic time step (dt = "auto"): its control, its bounds, output times met
exactly, accuracy against the exact radius, and the explicit pressure-velocity limit of
the paper's coupling that bounds it."""


import numpy as np
import pytest

from phasetumour.commands.cli import main
from phasetumour.core.model import Model, radial_radius
from phasetumour.core.runfile import read_run
from phasetumour.diffuse.timestep import StepControl, step_bound
from phasetumour.scenario import ScenarioError, load_scenario

from shipped import RUNS, run_in_memory


def test_control_scales_the_step_to_the_change_of_phi_within_its_bounds():
    control = StepControl(1e-3, adaptive=True, bound=4e-3, tol=0.05)
    control.update(0.05 * 0.9 / 1.2, 1e-3)  # room for 1.2 times the step
    assert control.dt == pytest.approx(1.2e-3)
    control.update(1e-6, 1.2e-3)  # growth is capped at 3/2 per step
    assert control.dt == pytest.approx(1.8e-3)
    for _ in range(10):
        control.update(1e-6, control.dt)
    assert control.dt == 4e-3  # never above the bound
    control.update(1.0, 4e-3)  # a change far above the tolerance halves the step
    assert control.dt == 2e-3
    # a short step that ended at an output time is scaled by its own size: the same
    # change over a fifth of the step says the full step would change phi five times more
    control.update(0.9 * 0.05 / 5, 0.4e-3)
    assert control.dt == pytest.approx(2e-3)
    # a stop within 1.2 steps is reached exactly, within two steps in two halves
    assert control.size(0.3, 0.3023) == pytest.approx(0.0023)
    assert control.size(0.3, 0.3030) == pytest.approx(0.0015)
    assert control.size(0.3, 0.31) == 2e-3
    # never stretched beyond the bound
    at_bound = StepControl(4e-3, adaptive=True, bound=4e-3)
    assert at_bound.size(0.0, 4.4e-3) == pytest.approx(2.2e-3)
    fixed = StepControl(1e-3)
    fixed.update(1.0, 1e-3)
    assert fixed.dt == 1e-3


def test_bound_is_the_monotonicity_bound_and_for_the_paper_coupling_the_explicit_one():
    assert step_bound(0.05, 0.1, 1.0, "consistent") == pytest.approx(0.5 * 0.05**2 / 0.1)
    assert step_bound(0.05, 0.1, 0.1, "paper") == pytest.approx(0.3 * 0.1 * 0.05)
    assert step_bound(0.05, 0.1, 1.0, "paper") == pytest.approx(0.5 * 0.05**2 / 0.1)


@pytest.mark.parametrize("value, message", [
    ('"fast"', 'phase_field.dt: must be a positive number or "auto"'),
    ("-1e-3", "phase_field.dt: must be"),
])
def test_a_bad_time_step_is_refused_naming_the_key(value, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(")):
        load_scenario(RUNS / "radial-a1-g0.1.toml", overrides=[f"phase_field.dt={value}"])
    with pytest.raises(ScenarioError, match=r"phase_field.dt_tol: must be in \(0, 0.5\]"):
        load_scenario(RUNS / "radial-a1-g0.1.toml",
                      overrides=["phase_field.dt=auto", "phase_field.dt_tol=0.9"])


def test_auto_steps_meet_the_output_times_and_the_exact_radius(tmp_path):
    """radial-a1-g0.1 to t = 0.5: every snapshot at its time, the radius within 0.5 % of
    R(t) and within 2e-3 of the fixed-step run's error, in under half its steps
    (measured: 172 against 500, errors 1.23e-3 and 1.11e-3)."""
    argv = ["run", str(RUNS / "radial-a1-g0.1.toml"), "--quiet", "--set",
            "output.snapshot_every=0.125"]
    assert main(argv + ["--out", str(tmp_path / "fixed")]) == 0
    assert main(argv + ["--out", str(tmp_path / "auto"), "--set", "phase_field.dt=auto"]) == 0
    fixed = read_run(tmp_path / "fixed" / "radial-a1-g0.1.h5")
    auto = read_run(tmp_path / "auto" / "radial-a1-g0.1.h5")
    assert [s.t for s in auto.snapshots] == pytest.approx([0, 0.125, 0.25, 0.375, 0.5],
                                                             abs=1e-14)
    scenario = auto.scenario
    model = Model(**scenario.model)
    errors = {}
    for name, r in (("fixed", fixed), ("auto", auto)):
        t, radius = r.history["t"], r.history["radius"]
        exact = radial_radius(t, scenario.initial["radius"], model)
        errors[name] = np.abs(radius / exact - 1)
    steps = {"fixed": fixed.history["t"].size - 1, "auto": auto.history["t"].size - 1}
    dt = auto.history["dt"][1:]
    pf = scenario.phase_field
    print(f"steps {steps}, radius error at t = 0.5 {errors['fixed'][-1]:.2e} (fixed) "
          f"{errors['auto'][-1]:.2e} (auto), dt {dt.min():.2e} .. {dt.max():.2e}")
    assert dt.max() <= step_bound(pf.epsilon, model.b, model.alpha, pf.coupling)
    assert steps["auto"] < steps["fixed"] / 2
    assert errors["auto"].max() < 5e-3
    assert abs(errors["auto"][-1] - errors["fixed"][-1]) < 2e-3


def _oscillation(coupling, ratio):
    """Largest second difference of the radius over its largest first difference, in
    the second half of a run of the alpha = beta = 0.1 radial case at epsilon = 0.05
    with dt = ratio * alpha * epsilon (fixed)."""
    eps, alpha = 0.05, 0.1
    overrides = [f"phase_field.epsilon={eps}", f"phase_field.h_fine={eps / 3.2}",
                 "phase_field.h_interior=0.05", f"phase_field.dt={ratio * alpha * eps}",
                 f"phase_field.coupling={coupling}"]
    result = run_in_memory("radial-a0.1-b0.1", overrides, t_end=0.15)
    assert result.reason == "done"
    radius = result.column("radius")
    first, second = np.diff(radius), np.diff(radius, 2)
    half = second.size // 2
    return np.abs(second[half:]).max() / np.abs(first[half:]).max()


def test_the_paper_coupling_has_an_explicit_limit_the_consistent_one_has_not():
    """At alpha = 0.1, epsilon = 0.05 the paper's coupling oscillates from step to step
    at dt = 0.6 alpha epsilon and not at 0.3 (the automatic step's bound); the
    consistent coupling is smooth at 0.6 (measured: 0.007, 1.95 and 0.003)."""
    paper_below, paper_above = _oscillation("paper", 0.3), _oscillation("paper", 0.6)
    consistent = _oscillation("consistent", 0.6)
    print(f"oscillation: paper {paper_below:.3f} (0.3), {paper_above:.3f} (0.6); "
          f"consistent {consistent:.3f} (0.6)")
    assert paper_below < 0.05 and consistent < 0.05
    assert paper_above > 0.5
