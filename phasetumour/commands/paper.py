r"""``python -m phasetumour paper [--quick]``: every simulation of the paper, and a gallery.

Every scenario in runs/ with a ``figure`` label is run once with each solver it lists in
``paper_solvers`` (DIR/runs/<name>-<solver>.h5), then :mod:`phasetumour.graphics.gallery`
draws one PNG per figure and writes DIR/index.html.

``--quick`` runs the same scenarios on the coarse settings the tests use, so that the
whole gallery takes minutes; the pictures then show the start of each run only:

=====================  ==============================================================
output                 t_end capped at 1, six snapshots (t_end / 5 apart)
phase field            epsilon >= min(0.1, alpha/2), h_fine = epsilon/3, h_interior >= 0.125,
                       h_coarse >= 0.5,
                       dt = min(max(dt, 2e-3), alpha epsilon / 5, epsilon^2/(4 b))
parametric             dt = min(max(dt, 5e-3), 10 dt), vertices = max(N/2, min(N, 96)),
                       h_bulk = min(max(h_bulk, 0.1), 2 h_bulk)
=====================  ==============================================================

A run that its solver stops (a tissue that vanishes, a front that would cross itself)
keeps its file and appears in the gallery with how it ended. A run file that already
ended by itself (reached t_end, or was stopped by its solver) with the same settings is
reused, not run again, so an interrupted gallery resumes where it stopped; ``--rerun``
runs everything afresh.

``--draw-only`` runs nothing and writes no run file: it draws the gallery from the run
files that DIR/runs already holds, finished or not (an unfinished one is drawn as far as
it got and says so in the index). A file that another process is writing is locked by
HDF5 and is left out with a message.
"""

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import SimulationError, UserError
from ..core.reuse import file_state as _file_state, finished
from ..core.runfile import unreadable
from ..core.solvers import get
from ..scenario import ScenarioError, load_scenario
from ..simulation import execute, prepare

QUICK_T_END = 1.0


@dataclass
class PaperRun:
    """One scenario run with one solver for the gallery."""

    scenario: object
    solver: str
    path: Path
    reason: str = ""
    seconds: float = 0.0
    steps: int = 0
    warnings: list = field(default_factory=list)  # from the solver's run_warnings


def quick_overrides(scenario, solver):
    """The ``--set`` overrides of ``--quick`` for one scenario and solver: the output
    schedule here, the solver's own table from its registration."""
    t_end = min(scenario.output.t_end, QUICK_T_END)
    # t_end / 5 is a whole number of steps for both solvers' quick dt in every paper
    # scenario (tests/test_paper.py checks it), so their snapshots share times
    # the paper's figure times lie past the quick t_end: spread the panels instead
    out = [f"output.t_end={t_end!r}", f"output.snapshot_every={t_end / 5!r}",
           "figure_times=[]"]
    return out + get(solver).quick_overrides(scenario)


def collect(directory, only=None):
    """The scenarios of ``directory`` that reproduce a paper figure, by file name.

    Parameters
    ----------
    only : list of str, optional
        Scenario names to keep (all when None); an unknown name is a :class:`UserError`.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise UserError(f"{directory}: no such directory")
    found = {}
    for file in sorted(directory.glob("*.toml")):
        try:
            scenario = load_scenario(file)
        except ScenarioError as exc:
            raise UserError(str(exc)) from None
        if scenario.figure:
            found[scenario.name] = file
    if only:
        unknown = [name for name in only if name not in found]
        if unknown:
            raise UserError(f"--only {unknown[0]}: no paper scenario of that name in "
                            f"{directory}")
        found = {name: found[name] for name in only}
    return found


def plan(files, out, quick=False):
    """The runs to make: one :class:`PaperRun` per scenario and listed solver, with files
    in ``out/runs`` (``out/runs-quick`` for ``quick``, so neither overwrites the other)."""
    runs = []
    folder = Path(out) / ("runs-quick" if quick else "runs")
    for file in files.values():
        try:
            base = load_scenario(file)
            for solver in base.paper_solvers:
                overrides = [f"solver={solver}"]
                scenario = load_scenario(file, overrides=overrides)
                if quick:
                    scenario = load_scenario(file, overrides=overrides
                                             + quick_overrides(scenario, solver))
                runs.append(PaperRun(scenario, solver, folder / f"{base.name}-{solver}.h5"))
        except ScenarioError as exc:
            raise UserError(f"{file}{' (quick settings)' if quick else ''}: {exc}") from None
    return runs


def run_all(runs, quiet=False, log=print, rerun=False):
    """Run every planned run in turn, writing its file; returns the runs with how each
    ended and how long it took (a finished identical run is reused unless ``rerun``)."""
    for k, item in enumerate(runs, 1):
        previous = None if rerun else finished(item.path, item.scenario)
        if previous is not None:
            item.steps, item.seconds, ended = previous
            item.reason = f"{ended} (reused)"
            log(f"[{k}/{len(runs)}] {item.scenario.name} ({item.solver}): reusing {item.path}")
            continue
        log(f"[{k}/{len(runs)}] {item.scenario.name} ({item.solver}) -> {item.path}")
        try:
            job = prepare(item.scenario)
        except (ValueError, SimulationError) as exc:
            item.reason = f"refused: {exc}"
            log(f"    {item.reason}")
            continue
        start = time.perf_counter()
        try:
            state, item.reason = execute(job, item.path, quiet=quiet)
        except UserError as exc:  # its file is being written by another process
            item.reason = f"refused: {exc}"
            log(f"    {item.reason}")
            continue
        except Exception as exc:  # a bug in one run must not cost the other runs
            item.reason = f"crashed: {type(exc).__name__}: {exc}"
            log(f"    {item.reason}")
            continue
        item.seconds, item.steps = time.perf_counter() - start, state.step
        if item.reason == "interrupted":
            break
    return runs


def existing(runs, log=print):
    """The planned runs whose files exist and can be read, with how each ended (an
    unfinished file: how far it got); nothing is run or written."""
    found = []
    for item in runs:
        if not item.path.is_file():
            continue
        try:
            item.steps, item.seconds, ended, t_last, same = _file_state(item.path,
                                                                        item.scenario)
        except (OSError, KeyError, IndexError, ValueError) as exc:
            log(f"{item.path}: not drawn ({unreadable(exc)})")
            continue
        item.reason = ended if ended is not None else (
            f"unfinished: stopped at t = {t_last:g} of {item.scenario.output.t_end:g}")
        if not same:
            item.reason += " (made with other settings than the scenario file's)"
        found.append(item)
    return found


def estimate(runs, steps=10, log=print):
    """Time the first ``steps`` steps of each planned run (files are not written).

    Returns rows ``(PaperRun, seconds per step, steps to t_end, estimated seconds)``. The
    estimate holds for the initial shape: a tissue that grows costs more per step later.
    """
    from ..core.timeloop import run

    rows = []
    for item in runs:
        try:
            job = prepare(item.scenario)
        except (ValueError, SimulationError) as exc:
            log(f"{item.scenario.name:<30} {item.solver:<12} refused: {exc}")
            continue
        dt = job.stepper.dt
        start = time.perf_counter()
        state, _ = run(job.stepper, steps * dt, [], state=job.state)
        per_step = (time.perf_counter() - start) / max(state.step, 1)
        # a stepper that chooses its steps has grown them by now: count at the last one
        total = int(round(item.scenario.output.t_end / job.stepper.dt))
        rows.append((item, per_step, total, per_step * total))
        log(f"{item.scenario.name:<30} {item.solver:<12} {1e3 * per_step:8.1f} ms/step "
            f"x {total:>7d} steps = {per_step * total / 60:7.1f} min")
    log(f"total at the initial shapes: {sum(r[3] for r in rows) / 3600:.1f} h")
    return rows


def main(args, runs_directory):
    """The ``paper`` command: run, draw, index. Returns the exit status."""
    from ..graphics.gallery import draw_gallery

    if args.estimate:
        estimate(plan(collect(runs_directory, args.only), Path(args.out), args.quick))
        return 0

    from ..core.outputs import output_directory

    planned = plan(collect(runs_directory, args.only), Path(args.out), args.quick)
    if args.draw_only:
        items = existing(planned)
        if not items:
            folder = planned[0].path.parent if planned else Path(args.out)
            if any(item.path.is_file() for item in planned):
                raise UserError(f"--draw-only: no run file in {folder} can be read now")
            raise UserError(f"--draw-only: no run file of these scenarios in {folder}; run "
                            "`python -m phasetumour paper` first")
        index = draw_gallery(items, output_directory(args.out), args.quick)
        print(f"wrote {index} from {len(items)} existing run files "
              f"({len(planned) - len(items)} planned runs not drawn)")
        return 0
    out = output_directory(args.out)
    output_directory(planned[0].path.parent if planned else out)
    items = run_all(planned, quiet=args.quiet, rerun=args.rerun)
    interrupted = any(item.reason == "interrupted" for item in items)
    index = draw_gallery([item for item in items if item.reason], out, args.quick)
    ran = [item for item in items if item.reason and not item.reason.endswith("(reused)")]
    reused = [item for item in items if item.reason.endswith("(reused)")]
    stopped = [item for item in items if item.reason and not item.reason.startswith("done")]
    warned = [item for item in items if item.warnings]
    print(f"wrote {index}: {len(ran)} runs in {sum(i.seconds for i in ran):.0f} s, "
          f"{len(reused)} reused"
          + (f", {len(stopped)} stopped early (see the index)" if stopped else "")
          + (f", {len(warned)} with a warning (see the index)" if warned else ""))
    if interrupted:
        print("phasetumour: interrupted; the gallery shows the runs made so far",
              file=sys.stderr)
        return 130
    return 0
