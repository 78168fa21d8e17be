"""Pictures: the raster and contour helpers against the live grid, and a smoke test of
``plot``, ``compare`` and ``movie`` on two tiny runs of one scenario (files exist, open as
images, have the size their figures ask for), plus their refusals."""

import shutil

import contourpy
import numpy as np
import pytest
from PIL import Image

from phasetumour.commands.cli import main
from phasetumour.diffuse.contour import zero_contours
from phasetumour.graphics import fields
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare

from shipped import RUNS


SOURCE = RUNS / "radial-a1-b0.1.toml"
COMMON = ["--t-end", "0.02", "--set", "output.snapshot_every=0.01", "--quiet"]
PHASE_FIELD = ["--set", "phase_field.h_fine=0.05", "--set", "phase_field.epsilon=0.15",
               "--set", "phase_field.h_interior=0.1", "--set", "phase_field.h_coarse=0.4",
               "--set", "phase_field.dt=0.002"]
PARAMETRIC = ["--solver", "parametric", "--set", "parametric.dt=0.005",
              "--set", "parametric.h_bulk=0.2", "--set", 'name="radial-parametric"']


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    assert main(["run", str(SOURCE), "--out", str(out), *COMMON, *PHASE_FIELD]) == 0
    assert main(["run", str(SOURCE), "--out", str(out), *COMMON, *PARAMETRIC]) == 0
    return out / "radial-a1-b0.1.h5", out / "radial-parametric.h5"


def test_levels_hold_every_leaf_once_and_contours_match_the_live_grid():
    scenario = load_scenario(SOURCE, overrides=["phase_field.h_fine=0.05",
                                                "phase_field.epsilon=0.15"])
    job = prepare(scenario)
    grid, phi, box = job.state.grid, job.state.phi, scenario.phase_field.box
    lv = fields.levels(grid.x, grid.y, grid.h, phi, box)
    assert len(lv) == len(np.unique(grid.h)) >= 3
    assert sum(np.isfinite(level.values).sum() for level in lv) == grid.n_cells
    # the drawn squares tile D exactly once
    covered = sum(np.isfinite(level.values).sum() * level.h**2 for level in lv)
    assert covered == pytest.approx((2 * box) ** 2, rel=1e-12)
    assert np.allclose(np.sort(np.concatenate([lv_.values[np.isfinite(lv_.values)]
                                               for lv_ in lv])), np.sort(phi))
    ours = fields.zero_level_set(grid.x, grid.y, grid.h, phi, box)
    # traced on the band's window: the same line as on the whole finest raster of D
    whole = contourpy.contour_generator(*fields.finest_raster(grid.x, grid.y, grid.h,
                                                              phi, box)).lines(0.0)
    assert len(ours) == len(whole) == len(zero_contours(grid, phi)) == 1
    assert np.allclose(ours[0], whole[0], atol=1e-12)
    r = np.hypot(ours[0][:, 0], ours[0][:, 1])
    assert np.abs(r - 1.5).max() < 0.05 * 0.15


def _image(path):
    with Image.open(path) as im:
        im.load()
        return im.size, getattr(im, "n_frames", 1)


def test_plot_writes_snapshot_and_history_figures(runs, tmp_path, capsys):
    pf, pm = runs
    assert main(["plot", str(pf), "--out", str(tmp_path), "--times", "0", "0.02"]) == 0
    assert main(["plot", str(pm), "--out", str(tmp_path), "--grid"]) == 0
    # two snapshots: 2 x 2.6 + 0.8 inches wide, two rows of 2.6 inches, at 110 dpi
    assert _image(tmp_path / "radial-a1-b0.1-snapshots.png") == ((660, 572), 1)
    # three snapshots of the parametric run, one row
    assert _image(tmp_path / "radial-parametric-snapshots.png") == ((946, 286), 1)
    for stem in ("radial-a1-b0.1", "radial-parametric"):
        assert _image(tmp_path / f"{stem}-history.png") == ((990, 374), 1)
    assert "wrote" in capsys.readouterr().out


def test_compare_reports_areas_and_interface_distance(runs, tmp_path, capsys):
    pf, pm = runs
    assert main(["compare", str(pf), str(pm), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines()[1:4]]
    assert [float(r[0]) for r in rows] == [0.0, 0.01, 0.02]
    # both start from the circle of radius 1.5: areas within 1 %, interfaces within
    # about one phase-field cell (0.047)
    for r in rows:
        assert abs(float(r[3].rstrip("%"))) < 1.0
        assert float(r[4]) < 0.05
    size, _ = _image(tmp_path / "radial-a1-b0.1-vs-radial-parametric.png")
    assert size[0] > 800 and size[1] > 600


def test_movie_has_one_frame_per_snapshot(runs, tmp_path, capsys):
    pf, _ = runs
    assert main(["movie", str(pf), "--format", "gif", "--out", str(tmp_path), "--quiet"]) == 0
    # 2 panels: (3.6 * 2 + 0.6) x 3.6 inches at 80 dpi
    assert _image(tmp_path / "radial-a1-b0.1.gif") == ((624, 288), 3)
    assert "3 frames" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["plot", "missing.h5"], "missing.h5: no such file"),
    (["plot", "{scenario}"], "not a phasetumour run file"),
    (["plot", "{pf}", "--times", "5"], "--times 5"),
    (["movie", "{pf}", "--format", "avi"], "invalid choice"),
    (["movie", "{pf}", "--fps", "0"], "--fps must be a positive integer"),
    (["compare", "{pf}", "{scenario}"], "not a phasetumour run file"),
    (["compare", "{pf}", "{pf}", "--times", "3"], "--times 3"),
])
def test_picture_commands_refuse_bad_input(runs, tmp_path, capsys, argv, message):
    pf, _ = runs
    argv = [a.format(scenario=SOURCE, pf=pf) for a in argv]
    assert main(argv + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not list(tmp_path.iterdir())


def test_compare_refuses_runs_without_a_common_time(runs, tmp_path, capsys):
    from phasetumour.core.runfile import read_run
    from phasetumour.graphics.compare import compare_figure

    pf, pm = runs
    a, b = read_run(pf), read_run(pm)
    b.snapshots = [s for s in b.snapshots if s.t > 0.015]
    for s in b.snapshots:
        s.t += 1e-3
    with pytest.raises(ValueError, match="no snapshot time in common"):
        compare_figure(a, b)


def test_compare_times_snap_to_common_snapshots(runs):
    from phasetumour.core.runfile import read_run
    from phasetumour.graphics.compare import compare_figure

    a, b = (read_run(p) for p in runs)
    fig, rows = compare_figure(a, b, times=[0.004, 0.011])
    panels = fig.subfigs[0].axes
    titles = [ax.get_title() for ax in panels if ax.get_title().startswith("t = ")]
    assert titles == ["t = 0", "t = 0.01"]


@pytest.mark.skipif(shutil.which("ffmpeg") is not None, reason="ffmpeg is installed here")
def test_mp4_without_ffmpeg_is_refused_before_anything_is_written(runs, tmp_path, capsys):
    pf, _ = runs
    out = tmp_path / "movies"
    assert main(["movie", str(pf), "--format", "mp4", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "phasetumour: error: movie: an MP4 needs ffmpeg on the PATH; use --format gif"
    assert not out.exists()


def test_gallery_rows_show_the_papers_times_when_the_run_reaches_them(runs):
    from phasetumour.graphics.gallery import shape_figure
    from phasetumour.core.runfile import read_run

    run = read_run(runs[0])  # snapshots at t = 0, 0.01, 0.02

    def titles(figure_times):
        fig = shape_figure([("pf", run)], figure_times={run.scenario.name: figure_times})
        return [ax.get_title() for ax in fig.axes if ax.axison and ax.get_title()]

    assert titles((0.0, 0.02)) == ["t = 0", "t = 0.02"]
    assert titles((0.02,)) == ["t = 0.02"]
    # the paper's last time lies past this run's end: its own snapshots, spread
    assert titles((0.0, 5.0)) == ["t = 0", "t = 0.01", "t = 0.02"]


def test_mesh_figure_windows_both_meshes_on_the_interface_tip(runs, tmp_path):
    from phasetumour.graphics.figures import save
    from phasetumour.graphics.meshes import mesh_figure
    from phasetumour.core.runfile import read_run

    pf, pm = (read_run(p) for p in runs)
    fig = mesh_figure(pf, pm)
    left, right = fig.axes[:2]
    # the radial tissue's rightmost point is (R, 0) with R = 1.5 + O(t): the window is
    # centred there, 50 of the finest cells (0.05 / 2^k) either side
    h_min = float(np.min(pf.snapshots[-1]["h"]))
    for ax in (left, right):
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert x1 - x0 == pytest.approx(100 * h_min) and y1 - y0 == pytest.approx(100 * h_min)
        assert 0.5 * (x0 + x1) == pytest.approx(1.5, abs=0.05) and abs(y0 + y1) < 2 * h_min
    assert "t = 0.02" in left.get_title() and "t = 0.02" in right.get_title()
    assert _image(save(fig, tmp_path / "m.png", dpi=50)) == ((420, 210), 1)


def test_overlay_row_pairs_only_times_both_runs_stored(runs):
    from dataclasses import replace

    from phasetumour.graphics.gallery import shape_figure
    from phasetumour.core.runfile import read_run

    pf, pm = (read_run(p) for p in runs)
    # the parametric run as the same scenario, stopped after t = 0.01
    pm = replace(pm, scenario=replace(pm.scenario, name=pf.scenario.name),
                 snapshots=pm.snapshots[:2])
    fig = shape_figure([("pf", pf), ("pm", pm)],
                       figure_times={pf.scenario.name: (0.0, 0.02)})
    grid = fig.axes[0].get_subplotspec().get_gridspec()
    assert grid.get_geometry() == (3, 2)
    panels = {(ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start): ax
              for ax in fig.axes if ax.get_subplotspec() is not None}
    titles = {k: ax.get_title() for k, ax in panels.items() if ax.axison}
    # pf at both times; pm at t = 0 only, with its t = 0.02 a labelled blank (not its
    # t = 0.01 snapshot); the overlay only where both stored the time
    assert titles == {(0, 0): "t = 0", (0, 1): "t = 0.02", (1, 0): "t = 0", (2, 0): "t = 0"}
    assert "t = 0.02: not reached" in panels[(1, 1)].texts[0].get_text()


def test_a_row_with_no_time_reached_is_labelled_not_drawn(runs):
    from dataclasses import replace

    from phasetumour.graphics.gallery import shape_figure
    from phasetumour.core.runfile import read_run

    pf = read_run(runs[0])
    stopped = replace(pf, snapshots=pf.snapshots[:1])  # as if it ended at t = 0
    fig = shape_figure([("pf", stopped)], figure_times={pf.scenario.name: (0.02,)})
    assert len(fig.axes) == 1 and not fig.axes[0].axison  # no panel, no colour bar
    assert fig.axes[0].texts[0].get_text().startswith("pf\nt = 0.02: not reached")


def test_a_series_of_one_time_runs_is_drawn_side_by_side(runs):
    """image_small_gam_old: three scenarios, each at its own single time, in one row as
    in the paper (not one above the other)."""
    from dataclasses import replace

    from phasetumour.graphics.gallery import shape_figure
    from phasetumour.core.runfile import read_run

    pf = read_run(runs[0])
    series = [(f"run {k}", replace(pf, scenario=replace(pf.scenario, name=f"run-{k}")))
              for k in range(3)]
    fig = shape_figure(series, figure_times={f"run-{k}": (0.01 * k,) for k in range(3)})
    grid = fig.axes[0].get_subplotspec().get_gridspec()
    assert grid.get_geometry() == (1, 3)
    drawn = sorted((ax.get_subplotspec().colspan.start, ax.get_title(), ax.get_ylabel())
                   for ax in fig.axes if ax.get_subplotspec() is not None and ax.axison
                   and ax.get_title())
    assert drawn == [(0, "t = 0", "run 0"), (1, "t = 0.01", "run 1"), (2, "t = 0.02", "run 2")]
