"""The front-tracking solver end to end: radial regression, refusals, a crossing front.

The radial cases run to t = 0.1 rather than the scenarios' 0.5: a step costs tens of
milliseconds (the cut-cell geometry, through shapely, dominates), and eight full runs
would take most of the suite's time budget.
"""

from pathlib import Path

import h5py
import numpy as np
import pytest

from phasetumour.cli import main
from phasetumour.model import Model, radial_pressure, radial_radius
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare
from phasetumour.timeloop import run
from phasetumour.trackers import MemoryTracker

RUNS = Path(__file__).resolve().parent.parent / "runs"
T_END = 0.1
RADIAL = ["radial-a1-b0.1", "radial-a0.1-b0.1", "radial-a1-b1", "radial-a0.1-b1",
          "radial-a1-g0.1", "radial-a0.1-g0.1", "radial-a1-g1", "radial-a0.1-g1"]


@pytest.mark.parametrize("name", RADIAL)
def test_radial_cases(name):
    scenario = load_scenario(RUNS / f"{name}.toml", overrides=["solver=parametric"],
                             t_end=T_END)
    model = Model(**scenario.model)
    job = prepare(scenario)
    memory = MemoryTracker(job.stepper)
    state, reason = run(job.stepper, scenario.output.t_end, [memory], state=job.state)
    assert reason == "done"
    R = radial_radius(state.t, scenario.initial["radius"], model)
    radius_error = abs(memory.column("radius")[-1] - R) / R
    u_exact = radial_pressure(R, R, model)
    u_error = np.abs(state.u - u_exact).max() / abs(u_exact)
    print(f"{name}: radius error {radius_error:.2e}, boundary pressure error {u_error:.2e}")
    assert radius_error < 2e-3
    assert u_error < 1e-2


def test_union_of_circles_is_refused(tmp_path, capsys):
    status = main(["run", str(RUNS / "merging.toml"), "--solver", "parametric",
                   "--set", "parametric.dt=0.001", "--set", "parametric.vertices=100",
                   "--set", "parametric.h_bulk=0.05", "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.strip().splitlines()) == 1
    assert "phase-field" in err
    assert not list(tmp_path.iterdir())


def test_crossing_front_stops_the_run_and_keeps_the_file(tmp_path, capsys, monkeypatch):
    from parametric import curve
    from parametric.simulation import ParametricStepper

    original_step = ParametricStepper.step

    def step(self, state):
        if state.step == 2:  # the third step's new polygon "crosses itself"
            monkeypatch.setattr(curve, "self_intersects", lambda X: True)
        original_step(self, state)

    monkeypatch.setattr(ParametricStepper, "step", step)
    status = main(["run", str(RUNS / "radial-a1-b0.1.toml"), "--solver", "parametric",
                   "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert status == 1
    assert "cross itself at t = 0.003" in err
    with h5py.File(tmp_path / "radial-a1-b0.1.h5", "r") as f:
        assert f.attrs["solver"] == "parametric"
        assert f["history/t"][-1] == pytest.approx(0.002)
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last.attrs["t"] == pytest.approx(0.002)
        for key in ("X", "u_vertices", "x", "y", "h", "u"):
            assert key in last
        assert last["X"].shape[1] == 2 and last["u_vertices"].shape == (last["X"].shape[0],)
