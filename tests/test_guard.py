"""The blow-up guard (issue 15, item 3), each failure injected into a real run.

A NaN or Inf in any field, a pressure CG that does not converge, an Allen-Cahn VI that
does not converge or a front that leaves the box stops the run: exit status 1, one line
on stderr naming the quantity, the step and the time, and the run file ends with the last
good state as a snapshot marked ``last_good``.
"""

import h5py
import numpy as np
import pytest

from phasetumour.commands.cli import main
from phasetumour.core.show import summary
from phasetumour.diffuse.allen_cahn import AllenCahn
from phasetumour.diffuse.pressure import PressureSolver
from parametric import bulk, front
from parametric import simulation as parametric_simulation

from shipped import RUNS

NAME = "radial-a1-b0.1"
DT = 0.002
FAILING_STEP = 3
TINY = ["--t-end", "0.02", "--set", "output.snapshot_every=0.01", "--quiet",
        "--set", "phase_field.h_fine=0.05", "--set", "phase_field.epsilon=0.15",
        "--set", "phase_field.h_interior=0.1", "--set", "phase_field.h_coarse=0.4",
        "--set", f"phase_field.dt={DT}", "--set", f"parametric.dt={DT}"]


def _on_call(monkeypatch, owner, name, call, before=None, after=None):
    """Wrap ``owner.name`` so that its ``call``-th call (from 1) runs ``before(args)``
    first or returns ``after(result)`` instead."""
    original = getattr(owner, name)
    calls = []

    def wrapped(*args, **kwargs):
        calls.append(1)
        if len(calls) == call and before is not None:
            before(args)
        result = original(*args, **kwargs)
        return after(result) if len(calls) == call and after is not None else result

    monkeypatch.setattr(owner, name, wrapped)


def _poison(value):
    def corrupt(result):
        if isinstance(result, tuple):
            first = result[0].copy()
            first.flat[len(first) // 2] = value
            return (first, *result[1:])
        out = result.copy()
        out.flat[len(out) // 2] = value
        return out
    return corrupt


def _stopped(tmp_path, capsys, solver, needle):
    status = main(["run", str(RUNS / f"{NAME}.toml"), "--solver", solver,
                   "--out", str(tmp_path), *TINY])
    err = capsys.readouterr().err
    assert status == 1, err
    assert err.count("\n") == 1, err
    assert needle in err
    assert f"[step {FAILING_STEP}, from t = {(FAILING_STEP - 1) * DT:g}]" in err
    path = tmp_path / f"{NAME}.h5"
    with h5py.File(path, "r") as f:
        snaps = sorted(f["snapshots"])
        last = f["snapshots"][snaps[-1]]
        assert last.attrs["last_good"]
        assert last.attrs["t"] == pytest.approx((FAILING_STEP - 1) * DT)
        assert f.attrs["last_good_snapshot"] == len(snaps) - 1
        assert f.attrs["ended"].startswith("error: ")
        assert f["history/t"].shape == (FAILING_STEP,)  # t = 0 and the good steps
        for key, value in last.items():
            if isinstance(value, h5py.Dataset):
                assert np.all(np.isfinite(value[()])), key
    assert "is the last good state" in summary(path)


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_a_non_finite_phi_stops_the_run(tmp_path, capsys, monkeypatch, value):
    _on_call(monkeypatch, AllenCahn, "step", FAILING_STEP, after=_poison(value))
    _stopped(tmp_path, capsys, "phase-field", "phi is not finite")


def test_a_non_finite_pressure_stops_the_run(tmp_path, capsys, monkeypatch):
    # the first solve is the initial state's
    _on_call(monkeypatch, PressureSolver, "solve", FAILING_STEP + 1, after=_poison(np.inf))
    _stopped(tmp_path, capsys, "phase-field", "u is not finite: 0 NaN and 1 Inf")


def test_a_pressure_cg_that_does_not_converge_stops_the_run(tmp_path, capsys, monkeypatch):
    def no_iterations(args):
        args[0].maxiter = 0
    _on_call(monkeypatch, PressureSolver, "solve", FAILING_STEP + 1, before=no_iterations)
    _stopped(tmp_path, capsys, "phase-field", "pressure CG did not reach")


def test_an_allen_cahn_vi_that_does_not_converge_stops_the_run(tmp_path, capsys,
                                                              monkeypatch):
    def one_sweep(args):
        args[0].maxiter = 1
    _on_call(monkeypatch, AllenCahn, "step", FAILING_STEP, before=one_sweep)
    _stopped(tmp_path, capsys, "phase-field", "projected SOR stopped at complementarity")


def test_an_interface_that_reaches_the_box_stops_the_run(tmp_path, capsys):
    """A fast-growing circle (Q = 40) in a box (half-width 1.9) with room for two steps
    of growth."""
    status = main(["run", str(RUNS / f"{NAME}.toml"), "--out", str(tmp_path), *TINY,
                   "--set", "model.Q=40", "--set", "phase_field.box=1.9"])
    err = capsys.readouterr().err
    assert status == 1, err
    assert err.count("\n") == 1 and "reached the edge of the box" in err
    assert f"[step {FAILING_STEP}, from t = {(FAILING_STEP - 1) * DT:g}]" in err
    with h5py.File(tmp_path / f"{NAME}.h5", "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last.attrs["last_good"]
        phi, x, y, h = (last[k][()] for k in ("phi", "x", "y", "h"))
        edge = np.maximum(np.abs(x), np.abs(y)) + h / 2 >= 1.9 - 1e-12
        assert edge.sum() > 100
        assert np.all(phi[edge] == -1.0)  # the kept state is still inside


def test_a_non_finite_front_stops_a_parametric_run(tmp_path, capsys, monkeypatch):
    _on_call(monkeypatch, front, "front_step", FAILING_STEP, after=_poison(np.nan))
    _stopped(tmp_path, capsys, "parametric", "X is not finite: 1 NaN")


def test_a_bulk_cg_that_does_not_converge_stops_a_parametric_run(tmp_path, capsys,
                                                                  monkeypatch):
    original = bulk.solve
    calls = []

    def solve(*args, **kwargs):
        calls.append(1)
        if len(calls) == FAILING_STEP + 1:
            kwargs["maxiter"] = 0
        return original(*args, **kwargs)

    monkeypatch.setattr(parametric_simulation.bulk, "solve", solve)
    _stopped(tmp_path, capsys, "parametric", "bulk CG did not reach")


def test_finite_values_that_overflow_the_check_sum_pass_silently():
    """The guard's one summing pass overflows on large finite fields: no warning, and
    the count, not the sum, decides."""
    import warnings

    from phasetumour.core.errors import SimulationError
    from phasetumour.core.guard import require_finite

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        require_finite(phi=np.full(4, 1e308))
        with pytest.raises(SimulationError, match="phi is not finite: 1 NaN and 0 Inf"):
            require_finite(phi=np.array([1e308, 1e308, np.nan]))
