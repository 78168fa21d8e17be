"""The front-tracking solver end to end: radial regression, refusals, a crossing front.

The radial cases run to the scenarios' t = 0.5 with dt = 5e-3 and h_bulk = 0.1 instead
of the files' 1e-3 and 0.05, so that the eight runs take about 30 s. Measured on all
eight: the largest radius error is 7.4e-4 with these settings, 1.1e-3 at dt = 5e-3 and
h_bulk = 0.05; the largest boundary-pressure error 9.6e-3 and 8.3e-3.
"""

import json

import h5py
import numpy as np
import pytest
import shapely

from parametric import curve
from parametric.settings import ParametricConfig
from parametric.simulation import ParametricStepper
from phasetumour.commands.cli import main
from phasetumour.core.model import Model, radial_pressure, radial_radius
from phasetumour.core.timeloop import run
from phasetumour.core.trackers import MemoryTracker
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare

from shipped import RUNS, run_in_memory


T_END = 0.5
COARSE = ["solver=parametric", "parametric.dt=0.005", "parametric.h_bulk=0.1"]
RADIAL = ["radial-a1-b0.1", "radial-a0.1-b0.1", "radial-a1-b1", "radial-a0.1-b1",
          "radial-a1-g0.1", "radial-a0.1-g0.1", "radial-a1-g1", "radial-a0.1-g1"]


@pytest.mark.parametrize("name", RADIAL)
def test_radial_cases(name):
    result = run_in_memory(name, COARSE, T_END)
    assert result.reason == "done"
    scenario, state, memory = result.scenario, result.state, result.memory
    model = Model(**scenario.model)
    R = radial_radius(state.t, scenario.initial["radius"], model)
    radius_error = abs(memory.column("radius")[-1] - R) / R
    u_exact = radial_pressure(R, R, model)
    u_error = np.abs(state.u - u_exact).max() / abs(u_exact)
    print(f"{name}: radius error {radius_error:.2e}, boundary pressure error {u_error:.2e}")
    # Regression guards at the tests' coarse settings (dt = 5e-3, h_bulk = 0.1), above the
    # largest measured over the eight cases: 7.4e-4 (radius) and 9.6e-3 (boundary pressure).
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


class _SlitAnnulus:
    """The annulus 0.6 < r < 1.2 with a slit of width ``gap`` along the positive x axis,
    sampled uniformly in arc length: a growing front whose two sides of the slit meet."""

    def __init__(self, gap):
        self.gap = gap

    def polygon(self, n):
        r0, r1, half = 0.6, 1.2, self.gap / 2
        a0, a1 = np.arcsin(half / r1), np.arcsin(half / r0)
        z = np.concatenate([r1 * np.exp(1j * np.linspace(a0, 2 * np.pi - a0, n // 2)),
                            r0 * np.exp(1j * np.linspace(2 * np.pi - a1, a1, n - n // 2))])
        ring = shapely.LinearRing(np.column_stack([z.real, z.imag]))
        s = np.linspace(0.0, ring.length, n, endpoint=False)
        return shapely.get_coordinates(shapely.line_interpolate_point(ring, s))

    def closest_curvature(self, x, y):
        return np.zeros_like(x)  # unused: beta = 0


def test_closing_slit_is_detected_when_the_sides_meet():
    """A real change of topology: the sides of a slit of width 0.04 grow into each other.

    Each side moves at about u/alpha = 0.7-0.8, so they meet near t = 0.02 / 0.75 = 0.027.
    """
    stepper = ParametricStepper(Model(Q=1.0, alpha=1.0, beta=0.0, gamma=0.1),
                                _SlitAnnulus(0.04), ParametricConfig(0.005, 200, 0.05))
    state = stepper.initial_state()
    assert not curve.self_intersects(state.X)
    state, reason = run(stepper, 1.0, [], state=state)
    assert reason.startswith("error: the front would cross itself at t = ")
    t_cross = float(reason.split("t = ")[1].split(";")[0])
    assert 0.015 <= t_cross <= 0.04
    assert state.t == pytest.approx(t_cross - 0.005)  # the last state is kept, and simple
    assert not curve.self_intersects(state.X)


def test_crossing_front_stops_the_run_and_keeps_the_file(tmp_path, capsys, monkeypatch):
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


def test_bench_reports_vertices_cells_and_the_split(monkeypatch, capsys):
    from parametric import bench

    monkeypatch.setattr(bench, "SCALING_H", (0.2, 0.1))
    monkeypatch.setattr(bench, "SCALING_STEPS", 2)
    assert main(["bench", "--solver", "parametric", "--t-end", "0.003", "--json",
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "geometry" in out and "cells^" in out
    result = json.loads(out.strip().splitlines()[-1])
    radial = result["cases"]["radial-a1-b0.1"]
    assert radial["steps"] == 3 and radial["vertices"] == 96
    # the disc of radius 1.5 covers about pi 1.5^2 / h^2 cells, plus the cut ones
    assert np.pi * 1.5**2 / 0.05**2 < radial["cells"] < np.pi * 1.6**2 / 0.05**2
    assert all(v > 0 for v in radial["split"].values())
    cells = result["scaling"]["cells"]
    assert 3.5 < cells[1] / cells[0] < 4.5


def test_non_convex_front_keeps_its_spacing_band_and_its_mass_balance():
    """The perturbed ellipse of runs/ (concave between its six bumps), full solver."""
    scenario = load_scenario(RUNS / "perturbed-ellipse-a0.1-g0.1.toml", t_end=0.3,
                             overrides=["parametric.h_bulk=0.1", "parametric.dt=0.002"])
    job = prepare(scenario)
    X0 = job.state.X
    hull = shapely.convex_hull(shapely.Polygon(X0)).area
    assert hull > 1.1 * curve.area(X0)

    class Band:
        def start(self, state, n_steps):
            self.ratios = []

        def step(self, state):
            self.ratios.append(curve.edge_lengths(state.X) / job.stepper.target)

        def finish(self, state, reason):
            pass

    band, memory = Band(), MemoryTracker(job.stepper)
    state, reason = run(job.stepper, 0.3, [band, memory], state=job.state)
    assert reason == "done" and len(band.ratios) == 150
    assert min(r.min() for r in band.ratios) >= 0.5
    assert max(r.max() for r in band.ratios) <= 1.6
    # d|Omega|/dt = Q |Gamma| - |Omega| - 2 pi gamma, step by step (trapezoidal rule)
    residual = np.abs(memory.column("mass_residual")[1:])
    rhs = np.abs(memory.column("mass_rhs")[1:])
    print(f"mass residual: mean {residual.mean() / rhs.mean():.2e}, "
          f"max {residual.max() / rhs.mean():.2e}")
    assert residual.mean() < 0.01 * rhs.mean()


def test_shrinking_tissue_stops_cleanly_when_it_is_below_the_grid(tmp_path, capsys):
    """alpha = 0.1, gamma = 1, beta = 0: the ellipse shrinks to a point (R' < 0 always)."""
    status = main(["run", str(RUNS / "ellipse-a0.1-g1.toml"), "--solver", "parametric",
                   "--set", "parametric.dt=0.005", "--set", "parametric.h_bulk=0.1",
                   "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert status == 1
    assert "the tissue has shrunk to area" in err and "h_bulk = 0.1" in err
    with h5py.File(tmp_path / "ellipse-a0.1-g1.h5", "r") as f:
        assert f.attrs["ended"].startswith("error: the tissue has shrunk")
        area = f["history/area"][()]
        assert area[-1] >= 4 * 0.1**2 and np.all(np.diff(area) < 0)

