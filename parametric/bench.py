"""``python -m phasetumour bench --solver parametric``: where a front-tracking step goes.

Three measurements, in one invocation so that their timings compare:

1. the alpha = 1, beta = 0.1 radial scenario to its t_end (0.5), and
2. the alpha = 0.1, beta = 1 ellipse (tip splitting) to t = 1, each at the scenario's
   own dt, vertex count and h_bulk, reporting vertices, bulk cells (inside and cut),
   median seconds per step and the mean split of a step between cut-cell geometry,
   assembly, the solve (multigrid levels and CG), reconstruction of the vertex values,
   the Dziuk front step and the spacing control (with the self-intersection test);
3. the radial case for a few steps at h_bulk = 0.1, 0.05, 0.025, 0.0125: cells, seconds
   per step, the growth per halving and the fitted exponent p of time ~ cells^p (the aim
   is p <= 1: linear in the inside and cut cells);
4. the cut-cell geometry alone on an 800-vertex star, by the edge integrals of
   :mod:`parametric.cutcell` and by the shapely clipping of the reference
   :mod:`parametric.cutcell_shapely`: median milliseconds of each and their ratio.

Timings are only comparable within one invocation; set OPENBLAS_NUM_THREADS=1.
"""

import json
import time

import numpy as np

from phasetumour.core.errors import SimulationError
from phasetumour.core.paths import SHIPPED_RUNS
from phasetumour.core.timeloop import run
from phasetumour.core.trackers import ProgressTracker, StepClockTracker
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare

from .cutcell import cut_cells
from .cutcell_shapely import cut_cells_shapely
from .simulation import TIMED

RUNS = SHIPPED_RUNS
CASES = (("radial-a1-b0.1", None), ("ellipse-a0.1-b1", 1.0))
SCALING_H = (0.1, 0.05, 0.025, 0.0125)
SCALING_STEPS = 40
GEOMETRY_H = (0.05, 0.025)
GEOMETRY_REPEATS = 11


def _sizes(state):
    return {"vertices": len(state.X), "cells": state.solution.x.size}


def measure(scenario, quiet=False):
    """Run ``scenario`` with the parametric solver; its figures as a dict."""
    job = prepare(scenario)
    stepper = job.stepper
    stepper.timings = dict.fromkeys(stepper.timings, 0.0)  # the initial solve is not a step
    clock = StepClockTracker(_sizes)
    bar = ProgressTracker(scenario.output.t_end, stepper.dt, enabled=not quiet)
    state, reason = run(stepper, scenario.output.t_end, [clock, bar], state=job.state)
    if reason != "done":
        raise SimulationError(f"{scenario.name}: the benchmark run ended early at "
                              f"t = {state.t:g}: {reason}")
    return {"t_end": state.t, "steps": state.step, "h_bulk": scenario.parametric.h_bulk,
            "vertices": int(clock.median("vertices")), "final_vertices": len(state.X),
            "cells": int(clock.median("cells")), "final_cells": int(state.solution.x.size),
            "seconds_per_step": clock.median("seconds"),
            "split": {k: stepper.timings[k] / state.step for k in TIMED}}


def geometry_medians(h, vertices=800, repeats=GEOMETRY_REPEATS):
    """Median seconds of :func:`cut_cells` and :func:`cut_cells_shapely` on the star
    r = 1.5 (1 + 0.2 cos 3 theta), interleaved so that both see the same machine."""
    theta = np.linspace(0.0, 2.0 * np.pi, vertices, endpoint=False)
    r = 1.5 * (1.0 + 0.2 * np.cos(3.0 * theta))
    X = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    times = {cut_cells: [], cut_cells_shapely: []}
    for _ in range(repeats):
        for method, seconds in times.items():
            start = time.perf_counter()
            method(X, h)
            seconds.append(time.perf_counter() - start)
    return {m.__name__: float(np.median(s)) for m, s in times.items()}


def _load(name, t_end, h_bulk=None):
    overrides = ["solver=parametric"]
    if h_bulk is not None:
        overrides.append(f"parametric.h_bulk={h_bulk!r}")
    return load_scenario(RUNS / f"{name}.toml", overrides=overrides, t_end=t_end)


def main(json_output=False, t_end=None, quiet=False):
    """Print the three tables (and a JSON line); returns the exit status."""
    cases = {}
    for name, case_end in CASES:
        scenario = _load(name, t_end if t_end is not None else case_end)
        cases[name] = measure(scenario, quiet)
    print("parametric solver, median s/step and mean split per step in ms")
    print(f"{'scenario':<16} {'t_end':>5} {'steps':>5} {'vertices':>8} {'cells':>6} "
          f"{'s/step':>7} " + " ".join(f"{k:>8.8}" for k in TIMED))
    for name, r in cases.items():
        split = " ".join(f"{1e3 * r['split'][k]:>8.2f}" for k in TIMED)
        print(f"{name:<16} {r['t_end']:>5g} {r['steps']:>5d} {r['vertices']:>8d} "
              f"{r['cells']:>6d} {r['seconds_per_step']:>7.4f} {split}")

    name = CASES[0][0]
    dt = _load(name, None).parametric.dt
    scaling = [measure(_load(name, SCALING_STEPS * dt, h), quiet) for h in SCALING_H]
    cells = np.array([r["cells"] for r in scaling], dtype=float)
    seconds = np.array([r["seconds_per_step"] for r in scaling])
    exponent = float(np.polyfit(np.log(cells), np.log(seconds), 1)[0])
    print(f"\n{name}, {SCALING_STEPS} steps per h_bulk")
    print(f"{'h_bulk':>7} {'cells':>6} {'s/step':>7} {'x time':>6} "
          + " ".join(f"{k:>8.8}" for k in TIMED))
    for k, r in enumerate(scaling):
        growth = f"{seconds[k] / seconds[k - 1]:>6.2f}" if k else f"{'':>6}"
        split = " ".join(f"{1e3 * r['split'][p]:>8.2f}" for p in TIMED)
        print(f"{r['h_bulk']:>7g} {r['cells']:>6d} {r['seconds_per_step']:>7.4f} {growth} "
              f"{split}")
    print(f"time per step ~ cells^{exponent:.2f} (cells grow "
          f"{np.exp(np.mean(np.diff(np.log(cells)))):.1f}x per halving of h_bulk)")
    geometry = {h: geometry_medians(h) for h in GEOMETRY_H}
    print(f"\ncut-cell geometry of an 800-vertex star, median of {GEOMETRY_REPEATS}")
    print(f"{'h':>7} {'edge integrals ms':>17} {'shapely ms':>10} {'ratio':>6}")
    for h, g in geometry.items():
        print(f"{h:>7g} {1e3 * g['cut_cells']:>17.2f} {1e3 * g['cut_cells_shapely']:>10.2f} "
              f"{g['cut_cells_shapely'] / g['cut_cells']:>6.1f}")
    if json_output:
        print(json.dumps({"cases": {k: {key: r[key] for key in ("steps", "vertices", "cells",
                                                                "seconds_per_step", "split")}
                                    for k, r in cases.items()},
                          "scaling": {"h_bulk": list(SCALING_H), "cells": cells.tolist(),
                                      "seconds_per_step": seconds.tolist(),
                                      "exponent": exponent},
                          "geometry": {str(h): g for h, g in geometry.items()}}))
    return 0
