"""``python -m phasetumour sweep``: a tiny 2 x 2 sweep through the local pool and through
a Dask LocalCluster gives the same table; a second invocation reuses every run; a
failed run is a row that says why; a bad sweep file is one line and exit status 2,
before anything is written. The labels and descriptors are tested on shapes made for
the purpose, without any solver."""

import sys
import time

import numpy as np
import pytest
import shapely

from phasetumour.analysis.labels import label
from phasetumour.analysis.morphology import describe
from phasetumour.commands.cli import main
from phasetumour.sweep.table import read_table

PREFIX = "phasetumour: error:"

# the TINY settings of tests/test_cli.py: about 5000 cells, 10 steps, well under a second
TINY_SET = """
[set]
"output.t_end" = 0.02
"output.snapshot_every" = 0.01
phase_field = {h_fine = 0.05, epsilon = 0.15, h_interior = 0.1, h_coarse = 0.4, dt = 0.002}
"""

SWEEP = """base = "radial-a1-b0.1"
description = "the 2 x 2 test sweep"

[axes]
model.alpha = [0.5, 1.0]
"model.beta" = {start = 0.05, stop = 0.1, num = 2, log = true}
""" + TINY_SET

NAMES = ["radial-a1-b0.1_alpha-0.5_beta-0.05", "radial-a1-b0.1_alpha-0.5_beta-0.1",
         "radial-a1-b0.1_alpha-1_beta-0.05", "radial-a1-b0.1_alpha-1_beta-0.1"]
# columns that say how a table was made, not what the runs computed
HOW = ("reused", "wall_seconds")


def _sweep(path, out, *extra):
    return main(["sweep", str(path), "--out", str(out), "--quiet", *extra])


def _numbers(rows):
    return [{k: v for k, v in row.items() if k not in HOW} for row in rows]


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The test sweep through the local pool of two workers: (sweep file, out, rows)."""
    folder = tmp_path_factory.mktemp("sweep")
    path = folder / "tiny.toml"
    path.write_text(SWEEP, encoding="utf-8")
    out = folder / "local"
    assert _sweep(path, out, "--workers", "2") == 0
    return path, out, read_table(out / "results.csv")


def test_the_table_has_a_row_per_run_named_after_its_values(local):
    _, out, rows = local
    assert [row["name"] for row in rows] == NAMES
    assert [(row["model.alpha"], row["model.beta"]) for row in rows] == [
        (0.5, 0.05), (0.5, 0.1), (1.0, 0.05), (1.0, 0.1)]
    for row in rows:
        assert row["ended"] == "done" and row["reused"] is False
        assert row["solver"] == "phase-field" and row["model.Q"] == 1.5
        assert row["t_final"] == pytest.approx(0.02) and row["snapshots"] == 3
        assert row["label"] == "round" and row["lobes"] == 0
        assert row["components"] == 1 and row["holes"] == 0
        assert row["isoperimetric"] == pytest.approx(1, abs=1e-3)
        assert row["aspect"] == pytest.approx(1, abs=1e-3)
        assert (out / row["file"]).is_file()
        # the zero contour of phi against the exact circle, R = 2Q + (R0 - 2Q) exp(-t/2)
        exact = 3.0 - 1.5 * np.exp(-0.01)
        assert row["radius"] == pytest.approx(exact, rel=3e-3)
        assert row["radius_initial"] == pytest.approx(1.5, rel=1e-3)


def test_a_second_invocation_reuses_every_run(local, capsys):
    path, out, rows = local
    stamps = [(out / row["file"]).stat().st_mtime_ns for row in rows]
    start = time.perf_counter()
    assert _sweep(path, out) == 0
    seconds = time.perf_counter() - start
    again = read_table(out / "results.csv")
    assert all(row["reused"] for row in again)
    assert _numbers(again) == _numbers(rows)
    assert [(out / row["file"]).stat().st_mtime_ns for row in again] == stamps
    assert "4 reused, 0 failed" in capsys.readouterr().out
    assert seconds < 20  # no pool is started: well under a second when not loaded


def test_parquet_holds_the_same_table_when_pyarrow_is_there(local):
    parquet = pytest.importorskip("pyarrow.parquet")
    _, out, _ = local
    # the table on disk now: a second invocation may have rewritten both files
    rows = read_table(out / "results.csv")
    table = parquet.read_table(out / "results.parquet").to_pylist()
    assert [{k: v for k, v in row.items() if v is not None} for row in table] == [
        {k: v for k, v in row.items() if v is not None} for row in rows]


def test_a_failed_run_is_recorded_and_the_others_go_on(tmp_path, capsys):
    # the polygon cannot hold the merging tissue's two circles: refused when it starts
    path = tmp_path / "mixed.toml"
    path.write_text('base = "merging"\n[axes]\nsolver = ["parametric", "phase-field"]\n'
                    "[set]\noutput = {t_end = 1.0, snapshot_every = 0.25}\n"
                    "phase_field = {epsilon = 0.1, h_fine = 0.04, h_interior = 0.1, "
                    'h_coarse = 0.6, coupling = "consistent"}\n'
                    "parametric = {dt = 0.005, vertices = 48, h_bulk = 0.1}\n",
                    encoding="utf-8")
    assert _sweep(path, tmp_path / "out", "--workers", "1") == 1
    err = capsys.readouterr().err
    rows = {row["solver"]: row for row in read_table(tmp_path / "out" / "results.csv")}
    assert rows["parametric"]["ended"].startswith("refused: the polygon solver cannot")
    assert rows["parametric"]["label"] is None and rows["parametric"]["file"] is None
    assert "merging_solver-parametric: refused" in err
    merged = rows["phase-field"]
    assert merged["ended"] == "done" and merged["label"] == "merged"
    # the two circles of the zero contour have become one by t = 1
    assert (merged["components_max"], merged["components"], merged["holes"]) == (2, 1, 0)


def test_run_names_show_lists_strings_and_enough_digits(tmp_path):
    from phasetumour.sweep.plan import load_sweep

    path = tmp_path / "names.toml"
    path.write_text('base = "ellipse-a1-b0.1"\nprefix = "e"\n[axes]\n'
                    'initial.semi_axes = [[0.5, 1.0], [1.0, 1.0]]\n'
                    'solver = ["phase-field", "parametric"]\n'
                    'model.alpha = [0.1, 0.1000001]\n', encoding="utf-8")
    sweep = load_sweep(path, tmp_path / "out")
    names = [run.name for run in sweep.runs]
    # six digits would give 0.1 twice: every value then gets the digits it needs
    assert names[:2] == ["e_semi_axes-0.5x1.0_solver-phase-field_alpha-0.1",
                         "e_semi_axes-0.5x1.0_solver-phase-field_alpha-0.1000001"]
    assert names[-1].startswith("e_semi_axes-1.0x1.0_solver-parametric_alpha-0.1000001")
    assert [run.scenario.name for run in sweep.runs] == names
    assert sweep.runs[0].scenario.initial["semi_axes"] == [0.5, 1.0]
    assert sweep.runs[0].path == tmp_path / "out" / "runs" / f"{names[0]}.h5"


SHRINKING = """base = "radial-a1-b0.1"
prefix = "shrink"
[axes]
model.gamma = [0.5, 1.0]
[set]
solver = "parametric"
model = {Q = 0.1, beta = 0.0}   # beta + gamma > 0 holds in every run, not in the base
initial.radius = 0.5
output = {t_end = 0.5, snapshot_every = 0.05}
parametric = {dt = 0.005, vertices = 32, h_bulk = 0.05}
"""


def test_a_run_its_solver_stops_is_a_result_and_is_reused(tmp_path, capsys):
    # R' = Q - R/2 - gamma/R < 0: the polygon shrinks until the bulk grid cannot hold it
    path = tmp_path / "shrink.toml"
    path.write_text(SHRINKING, encoding="utf-8")
    for reused in (False, True):
        assert _sweep(path, tmp_path / "out") == 0
        rows = read_table(tmp_path / "out" / "results.csv")
        assert [row["name"] for row in rows] == ["shrink_gamma-0.5", "shrink_gamma-1"]
        for row in rows:
            assert row["ended"].startswith("error: the tissue has shrunk")
            assert row["label"] == "shrinking" and row["reused"] is reused
            assert row["t_final"] < 0.5 and row["area"] < 0.05 * row["area_initial"]
    assert "2 reused, 0 failed; shrinking 2" in capsys.readouterr().out


BAD = [
    ("base = 'radial-a1-b0.1'\nbogus = 1\n[axes]\nmodel.alpha = [1.0]\n", "bogus"),
    ("[axes]\nmodel.alpha = [1.0]\n", "base"),
    ("base = 'no-such-scenario'\n[axes]\nmodel.alpha = [1.0]\n", "no-such-scenario"),
    ("base = 'radial-a1-b0.1'\n", "axes"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpah = [1.0]\n", "model.alpah"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [1.0, -1.0]\n", "model.alpha = -1.0"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = []\n", "model.alpha"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = 1.0\n", "model.alpha"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = {start = 1, stop = 2, num = 0}\n", "num"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = {start = 0, stop = 1, num = 3, "
     "log = true}\n", "log"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [1.0, 1.0]\n", "repeated"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [1.0]\n[set]\nmodel.alpha = 2.0\n",
     "model.alpha"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [1.0]\n[set]\nmodel.beta = -2\n",
     "model.beta"),
    # each value is accepted alone (epsilon 0.075, beta 0.1 in the base), but together
    # dt = 0.002 breaks the Allen-Cahn bound dt < epsilon^2 / b = 0.00125
    ("base = 'radial-a1-b0.1'\n[axes]\nphase_field.epsilon = [0.15, 0.05]\n"
     "model.beta = [0.1, 2.0]\n[set]\nphase_field.dt = 0.002\n",
     "run radial-a1-b0.1_epsilon-0.05_beta-2"),
    ("base = 'radial-a1-b0.1'\n[axes\n", "invalid TOML"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [{a = 1}]\n", "not a scenario value"),
    ("base = 'radial-a1-b0.1'\n[axes]\nmodel.alpha = [1.0]\n[set]\n"
     "output.t_end = 1979-05-27\n", "set.output.t_end"),
]


@pytest.mark.parametrize("text, needle", BAD)
def test_a_bad_sweep_file_is_one_line_and_status_2(tmp_path, capsys, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    assert _sweep(path, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and "Traceback" not in err
    assert needle in err and "bad.toml" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("extra, needle", [
    (["--workers", "0"], "--workers"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler"),
    (["--return-files"], "--return-files"),
])
def test_bad_options_are_one_line_and_status_2(local, tmp_path, capsys, extra, needle):
    assert _sweep(local[0], tmp_path / "out", *extra) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and needle in err
    assert not (tmp_path / "out").exists()


def test_without_dask_the_scheduler_option_says_so(local, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    assert _sweep(local[0], tmp_path / "out", "--scheduler", "tcp://127.0.0.1:8786") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "dask.distributed is not installed" in err
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ made-up shapes

THETA = np.linspace(0, 2 * np.pi, 400, endpoint=False)


def polar(r, centre=(0.0, 0.0)):
    return shapely.Polygon(np.c_[centre[0] + r * np.cos(THETA), centre[1] + r * np.sin(THETA)])


def disc(x, y, r):
    return shapely.Point(x, y).buffer(r, 64)


def test_descriptors_of_made_up_shapes():
    circle = describe([polar(np.ones_like(THETA))])
    assert circle.isoperimetric == pytest.approx(1, abs=1e-4)
    assert circle.aspect == pytest.approx(1) and circle.lobes == 0 and circle.mode == 0
    ellipse = describe([shapely.affinity.scale(polar(np.ones_like(THETA)), 2.0, 1.0)])
    assert ellipse.aspect == pytest.approx(2, rel=1e-3)
    assert ellipse.lobes == 2 and ellipse.mode == 2
    flower = describe([polar(1 + 0.2 * np.cos(4 * THETA))])
    assert flower.lobes == 4 and flower.mode == 4
    assert flower.aspect == pytest.approx(1, abs=1e-3)
    annulus = describe([disc(0, 0, 2).difference(disc(0, 0, 1))])
    assert (annulus.components, annulus.holes) == (1, 1)
    assert annulus.area == pytest.approx(3 * np.pi, rel=1e-2)
    apart = describe([disc(-1.5, 0, 1), disc(1.5, 0, 1), disc(0, 3, 0.01)])
    assert apart.components == 2  # the speck is left out
    assert apart.aspect == pytest.approx(1, abs=1e-3)  # each disc is round
    assert describe([]).components == 0


def test_a_3d_snapshot_is_not_taken_for_a_plane_region():
    from phasetumour.analysis.fronts import snapshot_region

    arrays = {k: np.zeros(8) for k in ("x", "y", "z", "h", "phi")}
    with pytest.raises(ValueError, match="3D"):
        snapshot_region(arrays, box=1.0)


def test_labels_of_made_up_histories():
    circle, grown = describe([disc(0, 0, 1)]), describe([disc(0, 0, 1.2)])
    assert label([circle, grown]) == "round"
    ellipse = describe([shapely.affinity.scale(disc(0, 0, 1), 2.0, 1.0)])
    assert label([circle, ellipse]) == "elongating"
    flower = describe([polar(1 + 0.2 * np.cos(4 * THETA))])
    assert label([circle, flower]) == "tip-splitting"
    apart = describe([disc(-1.05, 0, 1), disc(1.05, 0, 1)])
    joined = describe([shapely.union(disc(-0.9, 0, 1.1), disc(0.9, 0, 1.1))])
    assert joined.components == 1 and joined.lobes == 2
    assert label([apart, joined]) == "merged"
    assert label([circle, describe([disc(0, 0, 0.8)]), describe([disc(0, 0, 0.5)])]) \
        == "shrinking"
    assert label([circle, describe([])]) == "shrinking"  # vanished
    ring = describe([disc(0, 0, 2).difference(disc(0.5, 0, 0.5))])
    assert label([circle, ring]) == "merged"  # arms that met enclosed a hole


# ------------------------------------------------------------------------- the atlas


def test_the_atlas_of_the_test_sweep(local, tmp_path, capsys):
    _, out, _ = local
    picture = tmp_path / "atlas.png"
    assert main(["atlas", str(out / "results.csv"), "--out", str(picture)]) == 0
    assert picture.stat().st_size > 10_000
    # unperturbed circles have no mode to grow: nothing to hold against the theory
    assert (tmp_path / "atlas-findings.txt").read_text() == ""
    assert "0 findings" in capsys.readouterr().out


def test_an_atlas_has_a_panel_per_value_of_the_other_keys_and_lists_findings(local, tmp_path,
                                                                          capsys):
    """A table made from the test sweep's: its four files under two values of a third
    key, as if at Q = 0.5 from an ellipse. Mode 2 grows where 3 alpha beta < 2 Q^3 = 0.25,
    at every point but alpha = 1, beta = 0.1: a round run there agrees with the theory,
    elsewhere it is a finding."""
    from phasetumour.sweep.table import write_table

    _, out, rows = local
    made = []
    for solver in ("phase-field", "parametric"):
        for row in rows:
            made.append(row | {"name": f"{row['name']}-{solver}", "solver": solver,
                               "model.Q": 0.5, "aspect_initial": 2.0, "lobes_initial": 2,
                               "file": str(out / row["file"])})
    made[0]["label"] = "elongating"  # agrees with the theory: not a finding
    write_table(made, list(made[0]), tmp_path)
    assert main(["atlas", str(tmp_path / "results.csv")]) == 0
    printed = capsys.readouterr().out
    assert "(8 runs, 2 panels)" in printed and "5 findings" in printed
    listed = [line.partition(":")[0]
              for line in (tmp_path / "atlas-findings.txt").read_text().splitlines()]
    assert listed == [row["name"] for row in made[1:]
                      if "alpha-1_beta-0.1-" not in row["name"]]
    assert printed.count("round where mode 2 grows") == 5
    assert (tmp_path / "atlas.png").stat().st_size > 10_000


@pytest.mark.parametrize("extra, needle", [
    (["--x", "model.delta"], "model.delta"),
    (["--x", "label"], "not a number"),
    (["--x", "model.beta", "--y", "model.beta"], "both"),
    (["--out", "/no/such/dir/atlas.png"], "/no/such/dir"),
])
def test_bad_atlas_options_are_one_line_and_status_2(local, capsys, extra, needle):
    assert main(["atlas", str(local[1] / "results.csv"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and needle in err


@pytest.mark.parametrize("text, needle", [
    ("", "not a results table"),
    ("a,b\n1,2,3\n", "line 2"),
    ("name,label\nx,round\n", "fewer than two keys"),
    (b"\xff\xfe", "not a results table"),
])
def test_a_file_that_is_not_a_results_table_is_refused(tmp_path, capsys, text, needle):
    path = tmp_path / "results.csv"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    assert main(["atlas", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(PREFIX) and needle in err


def test_findings_are_the_runs_that_disagree_with_linear_theory():
    from phasetumour.analysis.stability import findings, growth_rate

    # Q = 0.5: the steady circle (s = 1) is stable iff 3 alpha beta > 2 Q^3 = 0.25
    base = {"model.Q": 0.5, "model.gamma": 0.0, "aspect_initial": 2.0, "lobes_initial": 2,
            "radius_initial": 0.7}
    stable = base | {"model.alpha": 1.0, "model.beta": 1.0}
    unstable = base | {"model.alpha": 0.1, "model.beta": 0.1}
    assert growth_rate(stable) < 0 < growth_rate(unstable)
    rows = [stable | {"name": "a", "label": "elongating"},
            stable | {"name": "b", "label": "round"},
            unstable | {"name": "c", "label": "round"},
            unstable | {"name": "d", "label": "tip-splitting"},
            stable | {"name": "e", "label": "merged"},
            unstable | {"name": "f", "label": "round", "aspect_initial": 1.0,
                        "lobes_initial": 0}]
    assert [(row["name"], why) for row, _, why in findings(rows)] == [
        ("a", "elongating where the circle is linearly stable"),
        ("c", "round where mode 2 grows")]


def test_the_shipped_sweep_plans_without_running(tmp_path):
    from phasetumour.core.paths import SHIPPED_SWEEPS, sweep_path
    from phasetumour.sweep.plan import load_sweep

    # by name from any directory, as `sweep ellipse-ab` finds it
    assert sweep_path("ellipse-ab") == SHIPPED_SWEEPS / "ellipse-ab.toml"
    sweep = load_sweep(sweep_path("ellipse-ab"), tmp_path)
    assert len(sweep.runs) == 50 and len(sweep.axes["model.alpha"]) == 5
    assert sweep.axes["model.beta"][0] == 0.1 and sweep.axes["model.beta"][-1] == 1.0
    assert {run.scenario.solver for run in sweep.runs} == {"phase-field", "parametric"}
    assert not (tmp_path / "runs").exists()


# last in the file: the cluster leaves threads behind, and with threads the local pool
# forks from a fork server rather than from this process (slower to start)
def test_a_dask_cluster_gives_the_same_table(local, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    path, _, rows = local
    # in-process workers: no processes to start, and the run function is the same
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert _sweep(path, tmp_path / "dask", "--scheduler", address) == 0
        # workers that do not share the directory: each file comes back to the client
        assert _sweep(path, tmp_path / "sent", "--scheduler", address, "--return-files") == 0
    written = sorted(p.name for p in (local[1] / "runs").iterdir())
    assert {f"{name}.h5" for name in NAMES} <= set(written)  # and the XDMF beside each
    for out in ("dask", "sent"):
        assert _numbers(read_table(tmp_path / out / "results.csv")) == _numbers(rows)
        assert sorted(p.name for p in (tmp_path / out / "runs").iterdir()) == written


def test_the_pool_forks_only_before_numba_starts_its_threads():
    """GNU OpenMP stops a forked child that uses the threads its parent started; once
    the kernels have run on threads, the workers come from a fork server. In a fresh
    process (the tests' workers have started theirs), before and after."""
    import subprocess
    import sys

    from numba.np.ufunc import parallel as numba_parallel

    # pool_started reads this private flag; a numba that renames it must be noticed
    assert hasattr(numba_parallel, "_is_initialized")
    code = ("from phasetumour.sweep.pool import _context\n"
            "from phasetumour.core.parallel import dot, pool_started\n"
            "import numpy as np\n"
            "print(pool_started(), _context().get_start_method())\n"
            "dot(np.ones(10**5), np.ones(10**5), 10**5)\n"
            "print(pool_started(), _context().get_start_method())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "False fork"
    assert out[1] in ("True forkserver", "True spawn")
