"""The two curvature couplings against exact facts (docs/design.md §3.6).

The paper's coupling misses the radial solution by several per cent when beta = O(1);
the consistent one must not, and it must conserve mass to the sharp-interface balance.
"""

import numpy as np
import pytest

from phasetumour.core.model import Model, radial_radius

from shipped import RUNS, run_in_memory


def history(name, t_end=None, overrides=()):
    result = run_in_memory(name, overrides, t_end)
    assert result.reason == "done"
    return result.scenario, result.memory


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


@pytest.mark.parametrize("coupling", ["paper", "consistent"])
def test_paper_coupling_leaves_the_obstacle_inside_the_tissue_below_its_bound(coupling):
    """alpha = beta = 0.1, epsilon = 0.1: the paper's forcing pi u/(4 alpha) keeps phi = 1
    in the bulk only while u >= -4 alpha b/(pi epsilon) = -0.127, and the radial pressure
    inside is near u(R) - R^2/4 = -0.48. The consistent forcing vanishes at phi = 1."""
    from phasetumour.diffuse.diagnostics import warnings

    overrides = [f"phase_field.coupling={coupling}", "phase_field.epsilon=0.1",
                 "phase_field.h_fine=0.03", "phase_field.h_interior=0.1",
                 "phase_field.dt=0.002"]
    result = run_in_memory("radial-a0.1-b0.1", overrides, t_end=0.1)
    assert result.reason == "done"
    scenario, state, memory = result.scenario, result.state, result.memory
    history = {k: memory.column(k) for k in ("t", "u_min")}
    bound = result.stepper.allen_cahn.bulk_bound
    grid, phi = state.grid, state.phi
    # cells with |phi| < 1 against the band of a sin profile, pi epsilon |Gamma|: a cell
    # partly in the band counts whole, at most one cell of width h on either side, so
    # the two differ by at most 2 h |Gamma|, a fraction 2 h / (pi epsilon) = 0.19
    band = float(grid.area[np.abs(phi) < 1].sum())
    expected = np.pi * 0.1 * 2 * np.pi * memory.column("radius")[-1]
    print(f"{coupling}: u_min {history['u_min'].min():.3f} (bound {bound:.3f}), "
          f"band area {band:.3f} against {expected:.3f}")
    if coupling == "paper":
        assert bound == pytest.approx(-4 * 0.1 * 0.1 / (np.pi * 0.1))
        assert "from t = 0 the pressure" in warnings(scenario, history)[0]
        # phi sinks inside until the pressure is lifted to the bound: the flat pressure
        # of such runs
        assert history["u_min"][-1] == pytest.approx(bound, rel=0.05)
        assert band > 2 * expected
    else:
        assert bound == -np.inf and warnings(scenario, history) == []
        assert history["u_min"].min() < -0.4  # the same pressure, and phi stays 1 under it
        assert band == pytest.approx(expected, rel=2 * 0.03 / (np.pi * 0.1))


def test_run_and_show_warn_when_the_paper_coupling_passes_its_bulk_bound(tmp_path, capsys):
    from phasetumour.commands.cli import main

    argv = ["run", str(RUNS / "radial-a0.1-b0.1.toml"), "--out", str(tmp_path), "--quiet",
            "--t-end", "0.004", "--set", "output.snapshot_every=0.002"]
    coarse = ["--set", "phase_field.epsilon=0.1", "--set", "phase_field.h_fine=0.03",
              "--set", "phase_field.h_interior=0.1", "--set", "phase_field.dt=0.002"]
    assert main(argv + coarse) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("phasetumour: warning: from t = 0 ")
    assert main(["show", str(tmp_path / "radial-a0.1-b0.1.h5")]) == 0
    assert "coupling = \"consistent\"" in capsys.readouterr().err
    assert main(argv + coarse + ["--set", "phase_field.coupling=consistent"]) == 0
    assert capsys.readouterr().err == ""


def _mass_residual(name, t_end=0.5, since=0.2):
    """Mean |d|Omega|/dt - (Q|Gamma| - |Omega| + gamma oint kappa)| over [since, t_end],
    relative to the mean of the right-hand side."""
    scenario, memory = history(name, t_end=t_end)
    late = memory.column("t") >= since
    return (np.abs(memory.column("mass_residual")[late]).mean()
            / np.abs(memory.column("mass_rhs")[late]).mean())


def test_with_beta_the_consistent_coupling_keeps_the_sharp_mass_balance_the_paper_one_not():
    """The ellipse with alpha = 1, beta = 0.1 (epsilon = 0.075). In the sharp model beta
    drops out of the mass balance; the paper's diffuse Robin term does not integrate
    the curvature to kappa (docs/design.md 3.6), so its diffuse model does not keep the
    sharp balance. Measured over [0.2, 0.5]: 9.7e-2 (paper), 6.5e-4 (consistent)."""
    paper = _mass_residual("ellipse-a1-b0.1")
    consistent = _mass_residual("ellipse-a1-b0.1-consistent")
    print(f"mass residual: paper {paper:.2e}, consistent {consistent:.2e}")
    assert consistent < 2e-3  # regression guard, the order of the time-stepping error
    assert paper > 50 * consistent
