"""Command line: ``python -m phasetumour run | list | show | xdmf | converge | bench | plot |
compare | movie | paper | sweep | atlas``.

A user error (bad file, bad value, unwritable output) prints one line on stderr and
exits with status 2; a run that a solver had to stop, or a full disk, exits with status
1 after closing its file; Ctrl-C exits with 130 after writing a final snapshot.
"""

import argparse
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import UserError
from ..core.outputs import output_directory
from ..core.paths import SHIPPED_RUNS, scenario_path
from ..core.solvers import get, names, solvers
from .threads import add_threads_option, apply_threads, check_environment

EXIT_USER_ERROR = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        command = self.prog.removeprefix("phasetumour").strip()
        raise UserError(f"{command}: {message}" if command else message)


def _runs_directory():
    here = Path.cwd() / "runs"
    return here if here.is_dir() else SHIPPED_RUNS


def _output_path(directory, name):
    return output_directory(directory) / f"{name}.h5"


def cmd_run(args):
    from ..scenario import ScenarioError, load_scenario
    from ..core.runfile import read_history
    from ..simulation import execute, prepare, resume

    overrides = [*(args.set or ()), *([f"solver={args.solver}"] if args.solver else [])]
    checkpoint = None
    if args.resume is not None:
        given = [name for name, value in (("FILE", args.file), ("--set", args.set),
                                          ("--solver", args.solver), ("--out", args.out))
                 if value]
        if given:
            raise UserError(f"run --resume: {', '.join(given)} cannot be given: a run "
                            "continues with its own settings, in its own file")
        job, checkpoint = resume(args.resume, args.t_end)
        path = Path(args.resume)
    else:
        if args.file is None:
            raise UserError("run: the following arguments are required: file (or --resume FILE.h5)")
        try:
            scenario = load_scenario(scenario_path(args.file), overrides=overrides,
                                     t_end=args.t_end)
        except ScenarioError as exc:
            raise UserError(str(exc)) from None
        job = _prepare(prepare, scenario, args.file)
        path = _output_path(args.out or "out", scenario.name)
    scenario = job.scenario
    try:
        state, reason = execute(job, path, quiet=args.quiet, checkpoint=checkpoint)
    except OSError as exc:  # the file could not be opened: the run did not start
        what = path if checkpoint is not None else f"--out {args.out or 'out'}: {path}"
        raise UserError(f"{what}: cannot write ({exc})") from None
    last = job.stepper.diagnostics(state)
    # the size of the discretisation, in whatever the solver counts
    size = "".join(f"{int(last[key])} {key}, " for key in ("cells", "vertices") if key in last)
    print(f"{path}: {reason} at t = {state.t:g} after {state.step} steps, {size}"
          f"radius {last['radius']:.6g}")
    if reason.startswith("write failed"):
        print(f"phasetumour: error: {reason.removeprefix('write failed: ')}; the run "
              f"stopped at t = {state.t:g}, and the file keeps what was written before",
              file=sys.stderr)
        return 1
    _warn(scenario, read_history(path))
    if reason == "interrupted":
        return 130
    if reason.startswith("error"):
        print(f"phasetumour: {reason}", file=sys.stderr)
        return 1
    return 0


def _prepare(prepare, scenario, file):
    """``prepare(scenario)``, or a :class:`UserError` naming the file. Numerical warnings
    met on the way are shown only when it succeeds: a refusal is one line, and says why."""
    from ..core.errors import SimulationError

    with warnings.catch_warnings(record=True) as caught:
        try:
            job = prepare(scenario)
        except (ValueError, SimulationError) as exc:
            raise UserError(f"{file}: {exc}") from None
    for w in caught:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return job


def cmd_list(args):
    from ..scenario import list_scenarios

    directory = Path(args.directory) if args.directory else _runs_directory()
    if not directory.is_dir():
        raise UserError(f"{directory}: no such directory")
    for path, name, description in list_scenarios(directory):
        print(f"{Path(path).name:<28} {name:<24} {description}")
    return 0


def cmd_show(args):
    from ..core.runfile import read_history, read_scenario_text
    from ..core.show import summary
    from ..scenario import ScenarioError, loads_scenario

    if not Path(args.file).is_file():
        raise UserError(f"{args.file}: no such file")
    try:
        report = summary(args.file)
        text, history = read_scenario_text(args.file), read_history(args.file)
    except (OSError, KeyError) as exc:
        raise UserError(f"{args.file}: not a phasetumour run file ({exc})") from None
    print(report)
    line = _radial_comparison(text, history)
    if line:
        print(line)
    try:
        _warn(loads_scenario(text), history)
    except ScenarioError:  # a file from an older scenario format: nothing to check
        pass
    return 0


def cmd_xdmf(args):
    import h5py

    from ..core.runfile import unreadable, write_xdmf

    if not Path(args.file).is_file():
        raise UserError(f"{args.file}: no such file")
    if not h5py.is_hdf5(args.file):
        raise UserError(f"{args.file}: not an HDF5 file")
    try:
        path, count = write_xdmf(args.file)
    except OSError as exc:
        raise UserError(f"{args.file}: {unreadable(exc)}") from None
    except (KeyError, ValueError) as exc:
        raise UserError(str(exc).strip("'\"")) from None
    print(f"wrote {path}: {count} snapshots")
    return 0


def _warn(scenario, history):
    for message in get(scenario.solver).run_warnings(scenario, history):
        print(f"phasetumour: warning: {message}", file=sys.stderr)


def _radial_comparison(text, history):
    """For a circle, the final radius against the exact solution of the model."""
    from ..core.model import Model, radial_radius
    from ..scenario import ScenarioError, loads_scenario

    try:
        scenario = loads_scenario(text)
    except ScenarioError:
        return None
    if scenario.initial["shape"] != "circle" or not history.get("t", np.empty(0)).size:
        return None
    t, radius = history["t"][-1], history["radius"][-1]
    exact = radial_radius(t, scenario.initial["radius"], Model(**scenario.model))
    return (f"radius at t = {t:g}: {radius:.6g}, exact circle {exact:.6g}, "
            f"relative error {(radius - exact) / exact:+.3e}")


def cmd_converge(args):
    from .converge import format_table, study
    from ..graphics.figures import convergence_plot
    from ..core.errors import SimulationError
    from ..scenario import ScenarioError

    # written so that nan fails them too
    if (not all(0 < e < math.inf for e in args.epsilon)
            or len(set(args.epsilon)) != len(args.epsilon)):
        raise UserError("--epsilon: give distinct positive finite values")
    if not 0 < args.h_per_epsilon < math.inf:
        raise UserError(f"--h-per-epsilon: must be > 0 and finite, "
                        f"got {args.h_per_epsilon}")
    couplings = ("paper", "consistent") if args.coupling == "both" else (args.coupling,)
    try:
        base, table, label = study(scenario_path(args.file),
                                   sorted(args.epsilon, reverse=True), args.h_per_epsilon,
                                   couplings, args.t_end, args.quiet)
    except (ScenarioError, ValueError) as exc:
        raise UserError(str(exc)) from None
    except SimulationError as exc:
        print(f"phasetumour: {exc}", file=sys.stderr)
        return 1
    print(format_table(base.name, table, label))
    path = _output_path(args.out, f"{base.name}-converge").with_suffix(".png")
    print(f"wrote {convergence_plot(base.name, table, label, path)}")
    return 0


def cmd_bench(args):
    if args.t_end is not None and not 0 < args.t_end < math.inf:
        raise UserError(f"bench: --t-end must be positive and finite, got {args.t_end:g}")
    from ..core.errors import SimulationError
    from ..scenario import ScenarioError

    solver = get(args.solver)
    options = {"json_output": args.json, "t_end": args.t_end, "quiet": args.quiet}
    if args.plot is not None:
        if not solver.bench_plot:
            plotting = ", ".join(s.name for s in solvers().values() if s.bench_plot)
            raise UserError(f"bench: --plot is for the {plotting} solver")
        if not Path(args.plot).resolve().parent.is_dir():
            raise UserError(f"bench: --plot: no directory {Path(args.plot).parent}")
    if solver.bench_plot:
        options["plot_path"] = args.plot
    try:
        return solver.run_bench(**options)
    except ScenarioError as exc:  # a --t-end its scenarios refuse (too many steps)
        raise UserError(f"bench: {exc}") from None
    except SimulationError as exc:
        print(f"phasetumour: bench: {exc}", file=sys.stderr)
        return 1


def build_parser():
    parser = _Parser(prog="phasetumour",
                     description="Simulate the Eyles-King-Styles tissue-growth model.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario file and write DIR/<name>.h5 "
                         "(and DIR/<name>.xdmf)")
    run.add_argument("file", nargs="?",
                     help="scenario TOML file, or the name of a shipped one (list)")
    run.add_argument("--resume", metavar="FILE.h5",
                     help="continue this run file from its last snapshot (to --t-end)")
    run.add_argument("--out", help="output directory (default: out/)")
    run.add_argument("--t-end", type=float, help="override output.t_end")
    run.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                     help="override one scenario value (repeatable)")
    run.add_argument("--solver", choices=names(),
                     help="override the scenario's solver")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    add_threads_option(run)
    run.set_defaults(func=cmd_run)

    lst = sub.add_parser("list", help="the scenarios in runs/ with their descriptions")
    lst.add_argument("directory", nargs="?", help="directory of scenario files (default runs/)")
    lst.set_defaults(func=cmd_list)

    show = sub.add_parser("show", help="summary of a run file")
    show.add_argument("file", help="HDF5 file written by run")
    show.set_defaults(func=cmd_show)

    xdmf = sub.add_parser("xdmf", help="write FILE.xdmf beside a run file, to open it in "
                          "ParaView (every run writes it; for older run files)")
    xdmf.add_argument("file", help="HDF5 file written by run")
    xdmf.set_defaults(func=cmd_xdmf)

    conv = sub.add_parser("converge", help="error against epsilon, per coupling")
    conv.add_argument("file", help="scenario TOML file")
    conv.add_argument("--epsilon", type=float, nargs="+", required=True,
                      help="interface widths to run")
    conv.add_argument("--h-per-epsilon", type=float, default=4.0,
                      help="epsilon / h_fine (default 4)")
    conv.add_argument("--coupling", choices=("paper", "consistent", "both"), default="both")
    conv.add_argument("--t-end", type=float, help="override output.t_end")
    conv.add_argument("--out", default="out", help="directory of the PNG (default: out/)")
    conv.add_argument("--quiet", action="store_true", help="no progress bars")
    conv.set_defaults(func=cmd_converge)

    bench = sub.add_parser("bench", help="phase field: quadtree against uniform grid; "
                           "parametric: the split of a step and its growth with h_bulk")
    bench.add_argument("--solver", choices=names(),
                       default="phase-field", help="which solver to time")
    bench.add_argument("--json", action="store_true", help="end with one JSON line")
    bench.add_argument("--t-end", type=float,
                       help="model time (phase field: default 0.5; parametric: each "
                            "case's, 0.5 and 1)")
    bench.add_argument("--quiet", action="store_true", help="no progress bars")
    add_threads_option(bench)
    bench.add_argument("--plot", metavar="FILE.png",
                       help="phase field: also draw the cost against cells and the split")
    bench.set_defaults(func=cmd_bench)

    plot = sub.add_parser("plot", help="snapshot panels and histories of a run file")
    plot.add_argument("file", help="HDF5 file written by run")
    plot.add_argument("--times", type=float, nargs="+", help="snapshot times (default: 4 "
                      "spread over the run; the nearest stored snapshot is drawn)")
    plot.add_argument("--out", help="output directory (default: the file's)")
    plot.add_argument("--grid", action="store_true", help="draw the cells")
    plot.set_defaults(func=_graphics("cmd_plot"))

    compare = sub.add_parser("compare", help="two runs of a scenario: interfaces over each "
                             "other, areas and their Hausdorff distance against time")
    compare.add_argument("a", help="run file (the phase field, if one is, is drawn under)")
    compare.add_argument("b", help="run file")
    compare.add_argument("--times", type=float, nargs="+", help="common snapshot times")
    compare.add_argument("--out", help="output directory (default: the first file's)")
    compare.set_defaults(func=_graphics("cmd_compare"))

    movie = sub.add_parser("movie", help="every snapshot of a run as an animated GIF or MP4")
    movie.add_argument("file", help="HDF5 file written by run")
    movie.add_argument("--format", choices=("gif", "mp4"),
                       help="default: mp4 when ffmpeg is on the PATH, else gif")
    movie.add_argument("--fps", type=int, default=8, help="frames per second (default 8)")
    movie.add_argument("--out", help="output directory (default: the file's)")
    movie.add_argument("--grid", action="store_true", help="draw the cells")
    movie.add_argument("--quiet", action="store_true", help="no progress bar")
    movie.set_defaults(func=_graphics("cmd_movie"))

    paper = sub.add_parser("paper", help="run every simulation of the paper and write a "
                           "gallery (one PNG per figure, index.html)")
    paper.add_argument("--quick", action="store_true",
                       help="coarse settings and t_end <= 1: minutes instead of hours")
    paper.add_argument("--out", default="gallery", help="output directory (default gallery/)")
    paper.add_argument("--only", nargs="+", metavar="NAME", help="only these scenarios")
    paper.add_argument("--runs", help="directory of scenario files (default runs/)")
    what = paper.add_mutually_exclusive_group()
    what.add_argument("--rerun", action="store_true",
                      help="run again even where DIR/runs holds a finished identical run")
    what.add_argument("--estimate", action="store_true",
                      help="only time the first steps of each run and print how long the "
                           "gallery would take")
    what.add_argument("--draw-only", action="store_true",
                      help="run nothing: draw the gallery from the run files DIR/runs "
                           "already holds, finished or not")
    paper.add_argument("--quiet", action="store_true", help="no progress bars")
    paper.set_defaults(func=cmd_paper)

    sweep = sub.add_parser("sweep", help="the runs of a parameter sweep file, on a local "
                           "pool or a Dask cluster, and a table of their shapes")
    sweep.add_argument("file", help="sweep TOML file, or the name of a shipped one")
    sweep.add_argument("--out", help="output directory (default: out/<sweep file stem>)")
    sweep.add_argument("--workers", type=int,
                       help="local worker processes (default: one per core)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler (tcp://host:8786) instead of the "
                            "local pool; its workers must see --out")
    sweep.add_argument("--return-files", action="store_true",
                       help="with --scheduler: workers that do not see --out send each run "
                            "file back to the client")
    sweep.add_argument("--rerun", action="store_true",
                       help="run again even where DIR/runs holds a finished identical run")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(func=cmd_sweep)

    atlas = sub.add_parser("atlas", help="the final fronts of a sweep on the grid of two "
                           "keys, by label, against the linear stability of the circle")
    atlas.add_argument("results", help="the results.csv of a sweep")
    atlas.add_argument("--x", help="column across (default model.alpha, or the first "
                       "key that varies)")
    atlas.add_argument("--y", help="column up (default model.beta, or the second)")
    atlas.add_argument("--radius", choices=("steady", "initial"), default="steady",
                       help="where the mode-2 growth rate is taken (default steady)")
    atlas.add_argument("--out", help="PNG file (default: atlas.png beside the table)")
    atlas.set_defaults(func=cmd_atlas)
    return parser


def cmd_atlas(args):
    from .atlas import main as atlas_main

    return atlas_main(args)


def cmd_sweep(args):
    from .sweep import main as sweep_main

    return sweep_main(args)


def cmd_paper(args):
    from .paper import main as paper_main

    return paper_main(args, Path(args.runs) if args.runs else _runs_directory())


def _graphics(name):
    """A picture command, imported (with matplotlib) only when it runs."""
    def command(args):
        from ..graphics import commands

        return getattr(commands, name)(args)
    return command


def main(argv=None):
    try:
        check_environment()
        args = build_parser().parse_args(argv)
        apply_threads(args)
        return args.func(args)
    except UserError as exc:
        # Library messages (HDF5's among them) may span lines: the user gets one.
        print("phasetumour: error: " + " ".join(str(exc).split()), file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("phasetumour: interrupted before the run started", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): not an error, and nothing more to say.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
