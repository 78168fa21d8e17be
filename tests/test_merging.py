r"""Topology change: the two tumours of runs/merging.toml join into one simply connected
tissue (paper figure image_a10b01_col_old), at coarse settings.

Components of :math:`\{\varphi > 0\}` and of its complement are counted with
``scipy.ndimage.label`` on the finest lattice of each snapshot (4-connectivity for the
tissue, 8 for the complement, so a diagonal contact never counts as a join and never
cuts off a hole).
"""


import numpy as np
from scipy import ndimage

from phasetumour.commands.cli import main
from phasetumour.core.runfile import read_run
from phasetumour.graphics.fields import finest_raster

from shipped import RUNS


COARSE = ["--t-end", "1.5", "--set", "output.snapshot_every=0.1",
          "--set", "phase_field.epsilon=0.1", "--set", "phase_field.h_fine=0.033",
          "--set", "phase_field.h_interior=0.125", "--set", "phase_field.dt=0.004",
          "--quiet"]


def topology(snapshot, box):
    """(components of the tissue, components of its complement) of one snapshot."""
    _, _, phi = finest_raster(snapshot["x"], snapshot["y"], snapshot["h"], snapshot["phi"],
                              box)
    tissue = ndimage.label(phi > 0)[1]
    outside = ndimage.label(phi <= 0, structure=np.ones((3, 3)))[1]
    return tissue, outside


def test_two_tumours_merge_into_one_simply_connected_tissue(tmp_path):
    assert main(["run", str(RUNS / "merging.toml"), "--out", str(tmp_path), *COARSE]) == 0
    run = read_run(tmp_path / "merging.h5")
    box = run.scenario.phase_field.box
    counts = [topology(s, box) for s in run.snapshots]
    tissue = [c[0] for c in counts]
    print("components of {phi > 0} per snapshot:", tissue)
    assert tissue[0] == 2
    assert tissue[-1] == 1
    joined = tissue.index(1)
    assert 0 < joined < len(tissue) - 1
    # once joined, one tissue without holes: the complement stays one component
    assert all(c == (1, 1) for c in counts[joined:])
    # the history agrees: the total turning of the zero contour goes from -4 pi to -2 pi
    turning = run.history["curvature_integral"]
    assert np.isclose(turning[0], -4 * np.pi) and np.isclose(turning[-1], -2 * np.pi)
