"""The picture commands of the command line: ``plot``, ``compare`` and ``movie``.

Each takes the parsed arguments, raises :class:`phasetumour.core.errors.UserError` for what the
user can fix (a missing or foreign file, a time outside the run, an unwritable directory)
and prints the paths it wrote.
"""

from pathlib import Path

from tqdm import tqdm

from ..core.errors import UserError
from ..core.outputs import output_directory
from ..core.runfile import read_run


def load(path):
    """Read a run file, or say in one line why it cannot be read."""
    if not Path(path).is_file():
        raise UserError(f"{path}: no such file")
    try:
        run = read_run(path)
    except ValueError as exc:  # names the file already
        raise UserError(str(exc)) from None
    except (OSError, KeyError) as exc:
        raise UserError(f"{path}: not a phasetumour run file ({exc})") from None
    if not run.snapshots:
        raise UserError(f"{path}: the run has no snapshots")
    return run


def out_directory(directory, default):
    """``--out``, or the directory of the file ``default`` when it is not given."""
    return output_directory(directory if directory else Path(default).parent)


def check_times(run, times):
    """Refuse requested times outside the stored snapshots (by more than half a gap)."""
    if not times:
        return None
    stored = [s.t for s in run.snapshots]
    lo, hi = stored[0], stored[-1]
    slack = 0.5 * (hi - lo) / max(len(stored) - 1, 1)
    for t in times:
        if not lo - slack <= t <= hi + slack:
            raise UserError(f"--times {t:g}: {run.path} has snapshots from t = {lo:g} "
                            f"to {hi:g}")
    return times


def cmd_plot(args):
    from .figures import history_figure, is_3d_run, save, snapshot_figure

    run = load(args.file)
    times = check_times(run, args.times)
    out = out_directory(args.out, args.file)
    stem = Path(args.file).stem
    if is_3d_run(run):  # the panels of the paper's fig_phase_3d
        from .figures3d import solid_figure

        snapshots = solid_figure(run, times, grid=args.grid)
    else:
        snapshots = snapshot_figure(run, times, grid=args.grid)
    paths = [save(snapshots, out / f"{stem}-snapshots.png"),
             save(history_figure(run), out / f"{stem}-history.png")]
    for path in paths:
        print(f"wrote {path}")
    return 0


def cmd_compare(args):
    from .figures import is_3d_run, save

    a, b = load(args.a), load(args.b)
    if is_3d_run(a) != is_3d_run(b):
        raise UserError(f"compare: {args.a} and {args.b} are not both 2D or both 3D runs")
    if is_3d_run(a):  # volumes and the distance of the surfaces (graphics/compare3d.py)
        from .compare3d import compare_figure_3d as compare_figure
        from .compare3d import format_rows_3d as format_rows
    else:
        from .compare import compare_figure, format_rows
    times = check_times(b, check_times(a, args.times))
    try:
        fig, rows = compare_figure(a, b, times)
    except ValueError as exc:
        raise UserError(f"{args.a}, {args.b}: {exc}") from None
    out = out_directory(args.out, args.a)
    path = save(fig, out / f"{Path(args.a).stem}-vs-{Path(args.b).stem}.png")
    print(format_rows(a, b, rows))
    print(f"wrote {path}")
    return 0


def cmd_movie(args):
    from .movie import movie_format, write_movie

    if args.fps < 1:
        raise UserError(f"movie: --fps must be a positive integer, got {args.fps}")
    try:
        fmt = movie_format(args.format)
    except ValueError as exc:
        raise UserError(f"movie: {exc}") from None
    run = load(args.file)
    out = out_directory(args.out, args.file)
    path = out / f"{Path(args.file).stem}.{fmt}"
    with tqdm(total=len(run.snapshots), unit="frame", disable=args.quiet) as bar:
        write_movie(run, path, fmt, fps=args.fps, grid=args.grid, progress=bar.update)
    print(f"wrote {path} ({len(run.snapshots)} frames)")
    return 0
