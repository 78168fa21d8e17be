"""``python -m phasetumour paper --quick`` on a subset: the runs, one PNG per figure with the
layout's size, and an index that links them with their parameters."""

import re
import subprocess
import sys
from pathlib import Path

import h5py
from PIL import Image

from phasetumour.commands.cli import main
from phasetumour.commands.paper import collect, plan, quick_overrides
from phasetumour.scenario import load_scenario

RUNS = Path(__file__).resolve().parent.parent / "runs"


def test_every_paper_scenario_has_a_figure_and_quick_settings_within_bounds(tmp_path):
    files = collect(RUNS)
    figures = {load_scenario(f).figure for f in files.values()}
    for label in ("f:radial", "f:radial2", "f:stab", "image_a01b10_new", "image_a10b01_new",
                  "image_a01b01_new", "image_a01b01_thin_film_new", "image_a10b01_old",
                  "image_a10b01_col_old", "image_a01b01_old", "image_a01b01_nonsym_old",
                  "image_small_gam_old"):
        assert label in figures
    for item in plan(files, tmp_path, quick=True):
        sc, full = item.scenario, load_scenario(files[item.scenario.name])
        assert sc.solver == item.solver and item.path.parent.name == "runs-quick"
        assert sc.output.t_end == min(full.output.t_end, 1.0)
        if item.solver == "phase-field":
            b = sc.model["beta"] + sc.model["gamma"]
            assert sc.phase_field.dt == "auto" or \
                sc.phase_field.dt <= 0.25 * sc.phase_field.epsilon**2 / b * (1 + 1e-12)
            assert sc.phase_field.epsilon >= full.phase_field.epsilon
        else:
            p, q = sc.parametric, full.parametric
            assert q.dt <= p.dt <= 10 * q.dt and q.h_bulk <= p.h_bulk <= 2 * q.h_bulk
            assert q.vertices // 2 <= p.vertices <= q.vertices


def test_quick_overrides_coarsen_but_keep_the_interface_narrower_than_alpha():
    sc = load_scenario(RUNS / "ellipse-a0.1-b0.1.toml")
    quick = dict(o.split("=", 1) for o in quick_overrides(sc, "phase-field"))
    assert float(quick["phase_field.epsilon"]) == 0.05  # alpha / 2, not 0.1


def test_paper_quick_writes_gallery(tmp_path, capsys):
    out = tmp_path / "gallery"
    assert main(["paper", "--quick", "--out", str(out), "--only", "radial-a1-g1",
                 "ellipse-a0.1-b1", "--quiet"]) == 0
    assert "3 runs in" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "runs-quick").iterdir()) == [
        "ellipse-a0.1-b1-parametric.h5", "ellipse-a0.1-b1-parametric.xdmf",
        "radial-a1-g1-parametric.h5", "radial-a1-g1-parametric.xdmf",
        "radial-a1-g1-phase-field.h5", "radial-a1-g1-phase-field.xdmf"]
    with Image.open(out / "f_radial2.png") as im:
        assert im.size == (288, 540)  # one column of 3.2 x 6 inches at 90 dpi
    with Image.open(out / "image_a01b10_new.png") as im:
        assert im.size == (981, 225)  # one row of four panels
    index = (out / "index.html").read_text()
    assert set(re.findall(r"src='([^']+)'", index)) == {"f_radial2.png", "image_a01b10_new.png"}
    assert "&alpha; = 0.1, &beta; = 1" in index
    assert index.count("<td>done</td>") == 3


def test_paper_refuses_an_unknown_scenario(tmp_path, capsys):
    out = tmp_path / "gallery"
    assert main(["paper", "--quick", "--out", str(out), "--only", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--only nope" in err
    assert not out.exists()


def test_paper_reuses_a_finished_identical_run(tmp_path, capsys):
    runs = tmp_path / "runs"
    runs.mkdir()
    text = (RUNS / "ellipse-a0.1-b1.toml").read_text().replace("t_end = 12.6", "t_end = 0.05")
    (runs / "ellipse-a0.1-b1.toml").write_text(text)
    out = tmp_path / "gallery"
    argv = ["paper", "--quick", "--runs", str(runs), "--out", str(out), "--quiet"]
    assert main(argv) == 0
    run_file = out / "runs-quick" / "ellipse-a0.1-b1-parametric.h5"
    stamp = run_file.stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv) == 0
    assert "reusing" in capsys.readouterr().out
    assert run_file.stat().st_mtime_ns == stamp
    assert "done (reused)" in (out / "index.html").read_text()
    # how the paper shows the run is not part of the simulation
    (runs / "ellipse-a0.1-b1.toml").write_text(text.replace(
        'description = "', 'description = "edited: ').replace(
        'figure = "image_a01b10_new"', 'figure = "renamed"'))
    assert main(argv) == 0
    assert run_file.stat().st_mtime_ns == stamp
    (runs / "ellipse-a0.1-b1.toml").write_text(text.replace("vertices = 220", "vertices = 200"))
    assert main(argv) == 0
    assert run_file.stat().st_mtime_ns != stamp
    stamp = run_file.stat().st_mtime_ns
    assert main(argv + ["--rerun"]) == 0
    assert run_file.stat().st_mtime_ns != stamp
    # a file of another version of the package is run again: the defaults of the keys
    # its text leaves out may have changed
    with h5py.File(run_file, "r+") as f:
        f.attrs["version"] = "0.0.0"
    stamp = run_file.stat().st_mtime_ns
    assert main(argv) == 0
    assert run_file.stat().st_mtime_ns != stamp


def test_paper_estimate_times_the_first_steps_and_writes_no_run(tmp_path, capsys):
    out = tmp_path / "gallery"
    assert main(["paper", "--estimate", "--out", str(out), "--only", "ellipse-a0.1-b1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert re.search(r"ellipse-a0.1-b1 +parametric +[\d.]+ ms/step x +12600 steps", lines[0])
    assert lines[-1].startswith("total at the initial shapes")
    assert not (out / "runs").exists() or not list((out / "runs").iterdir())


def test_quick_snapshots_of_both_solvers_share_their_times(tmp_path):
    """Both solvers' quick runs of one scenario store snapshots at the same times, so the
    overlay row of a figure has all of them."""
    for item in plan(collect(RUNS), tmp_path, quick=True):
        sc = item.scenario
        dt = sc.phase_field.dt if item.solver == "phase-field" else sc.parametric.dt
        if dt == "auto":
            continue  # an adaptive stepper ends a step at every snapshot time
        steps = sc.output.snapshot_every / dt
        assert abs(steps - round(steps)) < 1e-9


def test_a_run_its_solver_stopped_is_reused_not_run_again(tmp_path, capsys):
    """The alpha = 0.1, gamma = 1 ellipse shrinks away (Q^2 < 2 gamma): the parametric
    solver stops it, and a second gallery call keeps that file and says how it ended."""
    runs = tmp_path / "runs"
    runs.mkdir()
    text = (RUNS / "ellipse-a0.1-g1.toml").read_text().replace(
        'paper_solvers = ["phase-field", "parametric"]', 'paper_solvers = ["parametric"]')
    (runs / "ellipse-a0.1-g1.toml").write_text(text)
    out = tmp_path / "gallery"
    argv = ["paper", "--quick", "--runs", str(runs), "--out", str(out), "--quiet"]
    assert main(argv) == 0
    assert "1 stopped early" in capsys.readouterr().out
    run_file = out / "runs-quick" / "ellipse-a0.1-g1-parametric.h5"
    stamp = run_file.stat().st_mtime_ns
    assert main(argv) == 0
    assert "0 runs in 0 s, 1 reused, 1 stopped early" in capsys.readouterr().out
    assert run_file.stat().st_mtime_ns == stamp
    index = (out / "index.html").read_text()
    assert re.search(r"<td>error: [^<]*cells of the bulk grid[^<]*\(reused\)", index)


def test_draw_only_draws_existing_files_and_never_runs(tmp_path, capsys):
    """``--draw-only`` draws what DIR/runs holds, says how far an unfinished run got,
    leaves out a file another process is writing, and refuses when there is nothing."""
    runs = tmp_path / "runs"
    runs.mkdir()
    for name in ("ellipse-a0.1-b1", "radial-a1-g1"):
        (runs / f"{name}.toml").write_text((RUNS / f"{name}.toml").read_text())
    out = tmp_path / "gallery"
    argv = ["paper", "--quick", "--runs", str(runs), "--out", str(out), "--quiet"]
    assert main(argv + ["--draw-only"]) == 2
    assert "--draw-only: no run file" in capsys.readouterr().err
    assert main(argv + ["--only", "ellipse-a0.1-b1"]) == 0
    run_file = out / "runs-quick" / "ellipse-a0.1-b1-parametric.h5"
    with h5py.File(run_file, "a") as f:  # as if the run had been interrupted
        del f.attrs["ended"]
        t_last = f["history/t"][-1]
    stamp = run_file.stat().st_mtime_ns
    capsys.readouterr()
    assert main(argv + ["--draw-only"]) == 0
    assert "from 1 existing run files (2 planned runs not drawn)" in capsys.readouterr().out
    assert run_file.stat().st_mtime_ns == stamp
    assert sorted(p.name for p in (out / "runs-quick").iterdir()) == [
        run_file.name, run_file.with_suffix(".xdmf").name]
    assert f"unfinished: stopped at t = {t_last:g} of 1" in (out / "index.html").read_text()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import h5py, sys, time; f = h5py.File(sys.argv[1], 'a'); "
         "print('open', flush=True); time.sleep(60)", str(run_file)],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "open"
        assert main(argv + ["--draw-only"]) == 2  # the only file is locked
        captured = capsys.readouterr()
        assert f"{run_file}: not drawn (in use by another process)" in captured.out
        assert "no run file in" in captured.err and "can be read now" in captured.err
        # a gallery run refuses to overwrite the file (h5py's "w" would truncate it)
        assert main(argv + ["--only", "ellipse-a0.1-b1"]) == 0
        captured = capsys.readouterr()
        assert f"refused: {run_file}: in use by another process" in captured.out
    finally:
        holder.kill()
        holder.wait()
    with h5py.File(run_file, "r") as f:  # intact (the holder itself touched its mtime)
        assert f["history/t"][-1] == t_last
    # a file made with other settings than the scenario file's is drawn, and says so
    (runs / "ellipse-a0.1-b1.toml").write_text(
        (RUNS / "ellipse-a0.1-b1.toml").read_text().replace("vertices = 220", "vertices = 200"))
    assert main(argv + ["--draw-only"]) == 0
    assert "other settings than the scenario file" in (out / "index.html").read_text()


def test_an_interrupted_gallery_counts_no_run_it_never_started_as_reused(tmp_path, capsys,
                                                                         monkeypatch):
    from parametric.simulation import ParametricStepper

    runs = tmp_path / "runs"
    runs.mkdir()
    for name in ("ellipse-a0.1-b1", "thin-ellipse"):
        (runs / f"{name}.toml").write_text((RUNS / f"{name}.toml").read_text())
    original, calls = ParametricStepper.step, []

    def step(self, state):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return original(self, state)

    monkeypatch.setattr(ParametricStepper, "step", step)
    out = tmp_path / "gallery"
    assert main(["paper", "--quick", "--runs", str(runs), "--out", str(out), "--quiet"]) == 130
    summary = capsys.readouterr().out.strip().splitlines()[-1]
    assert "1 runs in" in summary and "0 reused" in summary
    assert sorted(p.name for p in (out / "runs-quick").iterdir()) == [
        "ellipse-a0.1-b1-parametric.h5", "ellipse-a0.1-b1-parametric.xdmf"]
