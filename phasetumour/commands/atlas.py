"""``python -m phasetumour atlas RESULTS.csv``: the morphology map of a sweep.

The final front of every run (read from its run file, named in the table's ``file``
column relative to the table) on the grid of two swept keys (``--x``, ``--y``; by
default ``model.alpha`` and ``model.beta`` when both vary, else the first two keys
that vary), coloured by label, one panel per combination of the other keys that vary
(the solver, say), over the region where the mode-2 growth rate of the circle is
positive at the steady radius (``--radius steady``) or at the initial one (``--radius
initial``) (:mod:`phasetumour.analysis.stability`; drawn when both keys are model
parameters). The runs that disagree with the linear theory are printed and written
to ``<FILE>-findings.txt``.
"""

import csv
import math
from pathlib import Path

from ..analysis.fronts import region
from ..analysis.stability import MODE, findings
from ..analysis.summary import DESCRIPTORS
from ..core.errors import UserError
from ..core.runfile import read_run
from ..sweep.table import FIXED, read_table

__all__ = ["main", "axes_of"]

NOT_AXES = {"name", "file", *FIXED, *DESCRIPTORS}
MODEL = ("model.Q", "model.alpha", "model.beta", "model.gamma")


def axes_of(rows):
    """The columns that vary over the rows, in the table's order (the swept keys)."""
    return [k for k in rows[0] if k not in NOT_AXES
            and len({repr(row[k]) for row in rows}) > 1]


def _final_region(directory, row):
    """The region of the run's last snapshot, or None when it has no readable file."""
    if not row.get("file"):
        return None
    try:
        run = read_run(directory / row["file"])
    except (OSError, ValueError):
        return None
    return region(run, run.snapshots[-1]) if run.snapshots else None


def _panels(rows, x, y, others, directory, found):
    from ..graphics.atlas import Panel

    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in others), []).append(row)
    panels = []
    for values, group in groups.items():
        xs, ys = sorted({r[x] for r in group}), sorted({r[y] for r in group})
        cells = {(xs.index(r[x]), ys.index(r[y])):
                 (r.get("label"), _final_region(directory, r), r["name"] in found)
                 for r in group}
        fixed = group[0] if x in MODEL and y in MODEL else None
        initial = sorted(r["radius_initial"] for r in group
                         if isinstance(r.get("radius_initial"), float))
        panels.append(Panel(", ".join(f"{k} = {v}" for k, v in zip(others, values)),
                            cells, xs, ys, fixed,
                            initial[len(initial) // 2] if initial else math.nan))
    return panels


def main(args):
    """The ``atlas`` command; returns the exit status."""
    from ..graphics.atlas import draw_atlas

    path = Path(args.results)
    if not path.is_file():
        raise UserError(f"{path}: no such file")
    try:
        rows = read_table(path)
    except (OSError, UnicodeDecodeError, ValueError, csv.Error) as exc:
        raise UserError(f"{path}: not a results table of `python -m phasetumour sweep` "
                        f"({exc})") from None
    if not rows or "name" not in rows[0] or "label" not in rows[0]:
        raise UserError(f"{path}: not a results table of `python -m phasetumour sweep`")
    varying = axes_of(rows)
    default = ["model.alpha", "model.beta"] if {"model.alpha", "model.beta"} <= set(varying) \
        else varying[:2]
    x = args.x or (default[0] if default else None)
    y = args.y or (default[1] if len(default) > 1 else None)
    for option, key in (("--x", x), ("--y", y)):
        if key is None:
            raise UserError(f"{path}: fewer than two keys vary over the runs; an atlas "
                            "needs two (--x, --y)")
        if key not in rows[0]:
            raise UserError(f"{option} {key}: no such column in {path}")
        if not all(isinstance(row[key], (int, float)) and not isinstance(row[key], bool)
                   for row in rows):
            raise UserError(f"{option} {key}: not a number in every row of {path}")
    if x == y:
        raise UserError(f"--x and --y are both {x}")
    out = Path(args.out) if args.out else path.with_name("atlas.png")
    if not out.parent.is_dir():
        raise UserError(f"--out {out}: no directory {out.parent}")
    others = [k for k in varying if k not in (x, y)]
    found = findings(rows, args.radius)
    panels = _panels(rows, x, y, others, path.parent, {row["name"] for row, _, _ in found})
    draw_atlas(panels, x, y, out, args.radius, title=f"{path.parent.name}: final fronts")
    lines = [f"{row['name']}: {why} (lambda_{MODE} = {rate:+.3g} at the {args.radius} "
             f"radius)" for row, rate, why in found]
    report = out.with_name(out.stem + "-findings.txt")
    report.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    for line in lines:
        print(line)
    print(f"wrote {out} ({len(rows)} runs, {len(panels)} panel{'s' * (len(panels) > 1)}) "
          f"and {report}: {len(found)} finding{'s' * (len(found) != 1)} against the linear "
          f"theory (mode {MODE} at the {args.radius} radius)")
    return 0
