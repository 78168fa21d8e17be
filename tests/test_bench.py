"""``bench`` (phase field) on tiny settings: the report's figures are consistent with
each other and with what was run. Speed itself is never asserted."""

import json

import numpy as np

from phasetumour.commands.cli import main
from phasetumour.diffuse import bench


def test_bench_reports_work_units_the_split_and_the_scaling(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(bench, "WORK_CASES", (("merging", 0.0, 0.004, ["phase_field.dt=0.002"]),))
    monkeypatch.setattr(bench, "SCALING_H", (0.05, 0.025))
    monkeypatch.setattr(bench, "SCALING_STEPS", 2)
    plot = tmp_path / "bench.png"
    assert main(["bench", "--t-end", "0.003", "--json", "--quiet", "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    report = json.loads(out.strip().splitlines()[-1])
    quadtree, uniform = report["quadtree"], report["uniform"]
    assert quadtree["steps"] == uniform["steps"] == 3
    # the uniform grid has every cell at the band's size: more cells than the quadtree
    assert uniform["cells"] > 2 * quadtree["cells"]
    for result in (quadtree, *report["work_units"].values()):
        split = result["split"]
        assert set(split) == set(bench.PARTS) and all(v >= 0 for v in split.values())
        # the parts are timed inside the steps: on average they cannot pass the whole
        assert sum(split.values()) <= result["mean_seconds_per_step"] * (1 + 1e-9)
        assert result["work_units_per_step"] > 1
    assert set(report["work_units"]) == {"radial-a1-b0.1 (quadtree)", "merging"}
    cells = np.array(report["scaling"]["cells"])
    assert 2.0 < cells[1] / cells[0] < 4.5  # halving h refines the band (a curve)
    assert np.isfinite(report["scaling"]["exponent"])
    assert plot.stat().st_size > 10_000
