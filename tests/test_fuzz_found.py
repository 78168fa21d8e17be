"""What the fuzzing of ``test_fuzz.py`` found, one plain test per bug: the input, what it
did (in the comment), and what it does now."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import phasetumour.simulation
from phasetumour.commands.cli import main
from phasetumour.scenario import ScenarioError, load_scenario, loads_scenario

RUNS = Path(__file__).resolve().parent.parent / "runs"
RADIAL = RUNS / "radial-a1-b0.1.toml"          # phase field, with a [parametric] table
MERGING = RUNS / "merging.toml"                # phase field, dt = "auto", two circles
THIN = RUNS / "thin-ellipse.toml"              # parametric only
PERTURBED = RUNS / "perturbed-ellipse-a0.1-g0.1.toml"
# a parametric run of two steps on a coarse grid
COARSE_PARAMETRIC = ["--set", "parametric.vertices=48", "--set", "parametric.h_bulk=0.1",
                     "--set", "parametric.dt=0.005", "--t-end", "0.01",
                     "--set", "output.snapshot_every=0.005", "--quiet"]
PRECIOUS = b"\x89HDF\r\n\x1a\n" + b"the only copy"


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def refused(path, *overrides, t_end=None):
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides=overrides, t_end=t_end)
    message = str(info.value)
    assert len(message.splitlines()) == 1, message
    return message


def cli(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return status, out, err


def refused_by_cli(capsys, *argv):
    status, out, err = cli(capsys, *argv)
    assert status == 2, err
    assert out == "" and err.endswith("\n") and len(err.splitlines()) == 1, err
    assert err.startswith("phasetumour: error: ")
    return err


# ------------------------------------------------------------------- scenario values

def test_override_that_is_not_utf8(tmp_path, capsys):
    # a byte that is not UTF-8 on the command line ('\xff' arrives as '\udcff') was a
    # traceback from h5py, after the existing run file had been truncated
    out = tmp_path / "out"
    out.mkdir()
    (out / "radial-a1-b0.1.h5").write_bytes(PRECIOUS)
    err = refused_by_cli(capsys, "run", RADIAL, "--out", out, "--set", "description=\udcff")
    assert "override 'description=\\udcff': not UTF-8 text" in err
    assert (out / "radial-a1-b0.1.h5").read_bytes() == PRECIOUS


@pytest.mark.parametrize("override, expected", [
    # each of these was accepted, then crashed or hung the run
    ("output.snapshot_every=1e-300",  # a hang in the snapshot loop
     "output.snapshot_every: output.t_end / snapshot_every = 0.5 / 1e-300"),
    ("parametric.dt=1e-300", "parametric.dt: output.t_end / dt = 0.5 / 1e-300"),
    ("phase_field.dt=1e-300", "phase_field.dt: output.t_end / dt"),
    # "levels must satisfy 0 <= base 4 <= max 20 <= 15", naming the file
    ("phase_field.h_fine=1e-5", "phase_field.h_fine: 2 box / h_fine = 6e+05 cells across"),
    # a ZeroDivisionError, an OverflowError in the shape's foot-point solve
    ("initial.radius=1e-300", "initial.radius: must be in [1e-100, 1e100]"),
    ("initial.center=[1e308, 0.0]", "initial.center[0]: must be in [-1e100, 1e100]"),
    ("phase_field.epsilon=1e200", "phase_field.epsilon: must be in [1e-100, 1e100]"),
    ("initial.radius=0.01", "initial.radius: 0.01 is below one fine cell"),
    # the pressure solve's norms overflowed: "pressure CG did not reach ... (residual nan)"
    ("model.Q=1e200", "model.Q: must be in [1e-100, 1e100]"),
    ("model.alpha=1e-300", "model.alpha: must be in [1e-100, 1e100]"),
    ("model.beta=1e300", "model.beta: must be in [0, 1e100]"),
])
def test_values_that_a_run_could_not_take(override, expected):
    assert refused(RADIAL, override).startswith(expected)


def test_the_limits_are_those_of_the_numerics():
    # the scenario package may not import the grid or the shapes: tie their limits here
    from phasetumour.diffuse.settings import MAX_LEVEL
    from phasetumour.grid.quadtree import build_quadtree
    from phasetumour.scenario.schema import MAX_MODE
    from phasetumour.shapes.base import ParametricShape

    def never(x, y, h, level):
        return np.zeros(np.shape(x), bool)

    assert build_quadtree(1.0, 0, MAX_LEVEL, never).max_level == MAX_LEVEL
    with pytest.raises(ValueError):
        build_quadtree(1.0, 0, MAX_LEVEL + 1, never)
    assert 4 * MAX_MODE == ParametricShape.n_samples


def test_t_end_whose_step_count_overflowed(capsys):
    # t_end / dt = inf: an OverflowError in the time loop
    err = refused_by_cli(capsys, "run", RADIAL, "--t-end", "1e308")
    assert "output.t_end / snapshot_every = 1e+308 / 0.1" in err


def test_snapshot_times_of_an_adaptive_run():
    # dt = "auto" made an array of t_end / snapshot_every snapshot times: a MemoryError
    assert refused(MERGING, "output.snapshot_every=1e-6").startswith("output.snapshot_every")


@pytest.mark.parametrize("override, expected", [
    # a segmentation fault: the grid's shape wrapped past the int64 range
    ("parametric.h_bulk=1e-90", "parametric.h_bulk: the initial shape (ellipse of "
                                "semi_axes, center) spans 2 in x or y, 2e+90 cells"),
    ("initial.semi_axes=[1e100, 0.1]", "parametric.h_bulk: the initial shape"),
    # an AssertionError: 'a kept cell lies on the edge of its grid'
    ("initial.center=[1e7, 0.0]", "initial.center: the initial shape (ellipse of "
                                  "semi_axes, center) reaches 1e+07 from the origin"),
    # 2**63 wrapped to an empty polygon, 10**400 was 'Maximum allowed size exceeded'
    ("parametric.vertices=9223372036854775808", "parametric.vertices: must be <= 1000000"),
    ("parametric.vertices=1" + "0" * 400, "parametric.vertices: must be <= 1000000"),
    ("initial.semi_axes=[1.0, 0.001]", "initial.semi_axes: 0.001 is below one cut cell"),
])
def test_parametric_grids_that_could_not_be_built(override, expected):
    assert refused(THIN, override).startswith(expected)


def test_cut_cells_refuse_a_grid_past_the_int64_range():
    from parametric.cutcell import validated

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="cells of size h = 1e-300"):
        validated(square, 1e-300)


@pytest.mark.parametrize("path, overrides, key", [
    # an OverflowError converting the mode number to a float
    (RADIAL, ['initial.shape="polar"', "initial.modes=[[1" + "0" * 400 + ", 0.1, 0.0]]"],
     "initial.modes[0][0]"),
    (PERTURBED, ["initial.mode=1" + "0" * 400], "initial.mode"),
])
def test_mode_numbers_past_the_float_range(path, overrides, key):
    assert refused(path, *overrides).startswith(f"{key}: must be <= 1024")


# ------------------------------------------------------------- messages naming the key

@pytest.mark.parametrize("path, overrides, expected", [
    # 'initial.radius: unknown key': the key changed was the shape
    (RADIAL, ['initial.shape="ellipse"'], "initial.radius: unknown key for shape = 'ellipse'"),
    (RADIAL, ['initial.shape="polar"'], "initial.modes: missing (shape = 'polar' needs it)"),
    # 'phase_field: missing table': the key changed was the solver
    (THIN, ["solver=phase-field"], "phase_field: missing table (solver = 'phase-field' "
                                   "needs it)"),
    # blamed the radius for a centre moved out of the box
    (RADIAL, ["initial.center=[2.0, 0.0]"], "initial.radius: the initial shape (circle of "
                                            "radius, center) reaches 3.5"),
])
def test_the_message_names_the_key_that_was_changed(path, overrides, expected):
    assert refused(path, *overrides).startswith(expected)


def test_unknown_key_with_a_newline_is_one_line():
    # it was two lines, 'model.a' and 'b: unknown key'
    text = RADIAL.read_text(encoding="utf-8")
    text = text.replace("[model]\n", '[model]\n"a\\nb" = 1\n')
    with pytest.raises(ScenarioError) as info:
        loads_scenario(text)
    assert str(info.value) == 'model."a\\nb": unknown key'


# ------------------------------------------------------------------- the command line

@pytest.mark.parametrize("argv, needle", [
    # a ScenarioError traceback
    (["bench", "--t-end", "inf"], "bench: --t-end must be positive and finite, got inf"),
    # an OverflowError traceback (t_end / dt = inf)
    (["bench", "--t-end", "1e308"], "bench: output.snapshot_every"),
    (["bench", "--solver", "parametric", "--t-end", "1e308"], "bench: output.snapshot_every"),
    # an OverflowError traceback from epsilon ** 2
    (["converge", RADIAL, "--epsilon", "1e200"], "phase_field.epsilon: must be in"),
    # nan passed the checks and was then refused under phase_field's keys
    (["converge", RADIAL, "--epsilon", "nan"], "--epsilon: give distinct positive finite"),
    (["converge", RADIAL, "--epsilon", "0.1", "--h-per-epsilon", "nan"],
     "--h-per-epsilon: must be > 0 and finite, got nan"),
])
def test_bench_and_converge_arguments(capsys, argv, needle):
    assert needle in refused_by_cli(capsys, *argv)


def test_one_step_far_past_t_end(tmp_path, capsys):
    # a step of 1e8 (allowed: beta = 1e-12 puts the bound epsilon^2/b at 2e10) for a
    # t_end of 0.004 hung counting the snapshot times up to t = 1e8, one by one
    coarse = ["phase_field.h_fine=0.05", "phase_field.epsilon=0.15",
              "phase_field.h_interior=0.1", "phase_field.h_coarse=0.4"]
    status, out, err = cli(capsys, "run", RADIAL, "--out", tmp_path, "--quiet",
                           "--set", "model.beta=1e-12", "--set", "phase_field.dt=1e8",
                           "--t-end", "0.004", "--set", "output.snapshot_every=0.002",
                           *(a for c in coarse for a in ("--set", c)))
    assert status == 0, err
    assert "done at t = 1e+08 after 1 steps" in out


def test_a_step_to_1e308_past_a_short_period():
    # found by the explore profile: parametric.dt = 1e308 (the parametric solver has no
    # step bound), so the next snapshot index t / snapshot_every overflowed to inf:
    # "cannot convert float infinity to integer"
    from types import SimpleNamespace

    from phasetumour.core.trackers import SnapshotTracker

    written = []
    writer = SimpleNamespace(write_snapshot=lambda t, arrays, **kw: written.append(t))
    tracker = SnapshotTracker(writer, SimpleNamespace(dt=1e308, snapshot=lambda s: {}), 1e-3)
    state = SimpleNamespace(t=0.0, step=0)
    tracker.start(state, None)
    state.t, state.step = 1e308, 1
    tracker.step(state)
    assert written == [0.0, 1e308]


@pytest.mark.parametrize("dt, every", [(0.002, 0.01), (0.003, 0.01), (0.002, 0.004),
                                       (0.1, 0.03), (1e-3, 1e-3), (0.7, 0.1)])
def test_snapshot_times_are_those_counting_gave(dt, every):
    from types import SimpleNamespace

    from phasetumour.core.trackers import SnapshotTracker

    written = []
    writer = SimpleNamespace(write_snapshot=lambda t, arrays, **kw: written.append(t))
    stepper = SimpleNamespace(dt=dt, snapshot=lambda state: {})
    tracker = SnapshotTracker(writer, stepper, every)
    state = SimpleNamespace(t=0.0, step=0)
    tracker.start(state, None)
    expected, next_index = [0.0], 1
    for step in range(1, 200):
        state.t, state.step = step * dt, step
        tracker.step(state)
        if state.t >= next_index * every - 0.5 * dt:  # what the tracker did before
            expected.append(state.t)
            while next_index * every - 0.5 * dt <= state.t:
                next_index += 1
    assert written == expected


def test_parametric_front_too_fast_for_its_step(tmp_path, capsys):
    # Q = 1e9: respaced into 7.7e8 vertices, a MemoryError traceback in the first step
    status, out, err = cli(capsys, "run", PERTURBED, "--out", tmp_path, "--set", "model.Q=1e9",
                           *COARSE_PARAMETRIC)
    assert status == 1
    assert err.splitlines()[-1].startswith("phasetumour: error: the front moved too far in "
                                           "one step at t = 0.005")
    assert main(["show", str(tmp_path / "perturbed-ellipse-a0.1-g0.1.h5")]) == 0


def test_bulk_solve_that_fails_before_the_run(tmp_path, capsys, monkeypatch):
    # the cut-cell CG's RuntimeError at t = 0 was a traceback (the phase field's is a
    # SimulationError, a refused scenario). Found with Q = 1.8e308, which the loader now
    # refuses itself, so the CG is made to fail here.
    from parametric.multigrid import BoxMultigrid
    monkeypatch.setattr(BoxMultigrid, "cg", lambda self, rhs, u, rtol, maxiter: (maxiter,
                                                                               np.nan))
    err = refused_by_cli(capsys, "run", PERTURBED, "--out", tmp_path, *COARSE_PARAMETRIC)
    assert "bulk CG did not reach" in err and str(PERTURBED) in err
    assert not tmp_path.joinpath("perturbed-ellipse-a0.1-g0.1.h5").exists()


def test_warnings_of_a_refused_preparation_are_not_shown(capsys, monkeypatch):
    # a huge h_bulk gave numpy's RuntimeWarning (two lines) above the one-line refusal
    def prepare(scenario):
        warnings.warn("invalid value encountered in divide", RuntimeWarning)
        raise ValueError("the polygon meets no cell of size h = 4e+16 with positive area")

    shown = []
    monkeypatch.setattr(phasetumour.simulation, "prepare", prepare)
    with warnings.catch_warnings():  # as outside pytest, which records warnings itself
        warnings.simplefilter("always")
        monkeypatch.setattr(warnings, "showwarning", lambda *args, **kw: shown.append(args))
        err = refused_by_cli(capsys, "run", RADIAL)
    assert "meets no cell" in err
    assert shown == []


def test_a_damaged_run_file_is_replaced_not_called_in_use(tmp_path, capsys):
    # HDF5 says 'bad superblock' of a damaged file, which has 'lock' in it: the run was
    # refused as if another process were writing the file
    out = tmp_path / "out"
    out.mkdir()
    (out / "radial-a1-b0.1.h5").write_bytes(PRECIOUS)
    status, stdout, err = cli(capsys, "run", RADIAL, "--out", out, "--t-end", "0.002",
                              "--set", "phase_field.h_fine=0.05",
                              "--set", "phase_field.epsilon=0.15",
                              "--set", "phase_field.h_interior=0.1",
                              "--set", "phase_field.h_coarse=0.4",
                              "--set", "phase_field.dt=0.002", "--quiet")
    assert status == 0, err
    assert main(["show", str(out / "radial-a1-b0.1.h5")]) == 0


@pytest.mark.parametrize("name", ["\ud800", "a\x00b"])
def test_a_scenario_file_name_no_file_system_holds(capsys, name):
    # found by the explore profile: a lone surrogate was a UnicodeEncodeError traceback
    # from pathlib (a NUL was a ValueError)
    assert "not a file name" in refused_by_cli(capsys, "run", name)
