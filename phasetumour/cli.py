"""Command line: ``python -m phasetumour run | list | show | bench``.

A user error (bad file, bad value, unwritable output) prints one line on stderr and
exits with status 2; a run that a solver had to stop exits with status 1 after writing
its file; Ctrl-C exits with 130 after writing a final snapshot.
"""

import argparse
import os
import sys
from pathlib import Path

EXIT_USER_ERROR = 2


class UserError(Exception):
    """Something the user can fix; reported as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        command = self.prog.removeprefix("phasetumour").strip()
        raise UserError(f"{command}: {message}" if command else message)


def _runs_directory():
    here = Path.cwd() / "runs"
    return here if here.is_dir() else Path(__file__).resolve().parent.parent / "runs"


def _output_path(directory, name):
    out = Path(directory)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {directory}: cannot create directory ({exc.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"--out {directory}: directory is not writable")
    return out / f"{name}.h5"


def cmd_run(args):
    from .scenario import ScenarioError, load_scenario
    from .simulation import execute, prepare
    from .stepper import SimulationError

    try:
        scenario = load_scenario(args.file, overrides=args.set or (), t_end=args.t_end)
        if args.solver:
            scenario = load_scenario(args.file, overrides=[*(args.set or ()),
                                     f"solver={args.solver}"], t_end=args.t_end)
    except ScenarioError as exc:
        raise UserError(str(exc)) from None
    try:
        job = prepare(scenario)
    except (ValueError, SimulationError) as exc:
        raise UserError(f"{args.file}: {exc}") from None
    path = _output_path(args.out, scenario.name)
    try:
        state, reason = execute(job, path, quiet=args.quiet)
    except OSError as exc:
        raise UserError(f"{path}: cannot write ({exc})") from None
    radius = job.stepper.diagnostics(state)["radius"]
    print(f"{path}: {reason} at t = {state.t:g} after {state.step} steps, "
          f"{state.grid.n_cells} cells, radius {radius:.6g}")
    if reason == "interrupted":
        return 130
    if reason.startswith("error"):
        print(f"phasetumour: {reason}", file=sys.stderr)
        return 1
    return 0


def cmd_list(args):
    from .scenario import list_scenarios

    directory = Path(args.directory) if args.directory else _runs_directory()
    if not directory.is_dir():
        raise UserError(f"{directory}: no such directory")
    for path, name, description in list_scenarios(directory):
        print(f"{Path(path).name:<28} {name:<24} {description}")
    return 0


def cmd_show(args):
    from .io import summary

    try:
        print(summary(args.file))
    except (OSError, KeyError) as exc:
        raise UserError(f"{args.file}: not a phasetumour run file ({exc})") from None
    return 0


def cmd_bench(args):
    from .bench import main as bench_main

    return bench_main(json_output=args.json, t_end=args.t_end, quiet=args.quiet)


def build_parser():
    parser = _Parser(prog="phasetumour",
                     description="Simulate the Eyles-King-Styles tissue-growth model.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario file and write DIR/<name>.h5")
    run.add_argument("file", help="scenario TOML file")
    run.add_argument("--out", default="out", help="output directory (default: out/)")
    run.add_argument("--t-end", type=float, help="override output.t_end")
    run.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                     help="override one scenario value (repeatable)")
    run.add_argument("--solver", choices=("phase-field", "parametric"),
                     help="override the scenario's solver")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)

    lst = sub.add_parser("list", help="the scenarios in runs/ with their descriptions")
    lst.add_argument("directory", nargs="?", help="directory of scenario files (default runs/)")
    lst.set_defaults(func=cmd_list)

    show = sub.add_parser("show", help="summary of a run file")
    show.add_argument("file", help="HDF5 file written by run")
    show.set_defaults(func=cmd_show)

    bench = sub.add_parser("bench", help="quadtree against uniform grid on a radial case")
    bench.add_argument("--json", action="store_true", help="end with one JSON line")
    bench.add_argument("--t-end", type=float, default=0.5, help="model time (default 0.5)")
    bench.add_argument("--quiet", action="store_true", help="no progress bars")
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except UserError as exc:
        # Library messages (HDF5's among them) may span lines: the user gets one.
        print("phasetumour: error: " + " ".join(str(exc).split()), file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("phasetumour: interrupted before the run started", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
