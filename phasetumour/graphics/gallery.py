"""The gallery of ``python -m phasetumour paper``: one PNG per paper figure and an index.

Layouts follow the paper's figures:

- radial figures (``f:radial``, ``f:radial2``): a column per parameter set, the radius
  against time above (parametric red, phase field black, the consistent-coupling twin
  grey, the exact solution as blue dots) and u along a ray below, at the last time
  every run of the column reached;
- shape figures: a row of pressure panels per scenario and solver at the times of the
  paper's figure (the scenario's ``figure_times``) or else four common times, and where
  both solvers ran, a last row with the phase field in red and blue and the
  parametric polygon over it (the paper's bottom row);
- f:meshes, drawn from the runs of image_a10b01_old (:mod:`.meshes`);
- 3D figures (``fig_phase_3d``): a column per time of the surface down x and down y, the
  section z = 0 and u on it (:func:`.figures3d.paper_figure`).
"""

import html
import re
from collections import defaultdict
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..core.model import Model, radial_pressure
from ..core.runfile import read_run, unreadable
from ..core.solvers import get
from . import meshes, panels
from .compare import matching_times, same_time
from .figures import box_of, draws_phi, exact_radius, is_3d_run, save, spread, under_over

RADIAL = ("f:radial", "f:radial2")


def _ray(snapshot):
    """Pressure along the positive x axis: (r, u) from the cells next to the ray."""
    s = snapshot
    if panels.is_phase_field(s):
        keep = (s["y"] > 0) & (s["y"] < s["h"]) & (s["x"] > 0) & (s["phi"] >= 0)
    else:
        keep = (np.abs(s["y"]) < s["h"]) & (s["x"] > 0) & (s["fraction"] >= 0.5)
    r = np.hypot(s["x"][keep], s["y"][keep])
    order = np.argsort(r)
    return r[order], s["u"][keep][order]


def radial_figure(entries):
    """``entries``: list of (title, [RunFile, ...]) per parameter set."""
    n = len(entries)
    fig, axes = plt.subplots(2, n, figsize=(3.2 * n, 6), squeeze=False, constrained_layout=True)
    for k, (title, runs) in enumerate(entries):
        ax_r, ax_u = axes[0, k], axes[1, k]
        # the pressure of every run at one time, which all of them reached
        t_last = min(run.snapshots[-1].t for run in runs)
        for run in runs:
            twin = run.scenario.name.endswith("-consistent")
            style = dict(color="0.55", ls="--") if twin else dict(color=get(run.solver).colour)
            label = "phase field, consistent" if twin else run.solver
            ax_r.plot(run.history["t"], run.history["radius"], label=label, **style)
            r, u = _ray(run.nearest([t_last])[0])
            ax_u.plot(r, u, label=label, **style)
        sc = runs[0].scenario
        model, t = Model(**sc.model), runs[0].history["t"]
        marks = np.linspace(t[0], t[-1], 11)
        ax_r.plot(marks, exact_radius(sc, marks), "o", ms=3,
                  color="tab:blue", label="exact")
        R = float(exact_radius(sc, t_last))
        rr = np.linspace(0, R, 9)
        ax_u.plot(rr, radial_pressure(rr, R, model), "o", ms=3, color="tab:blue",
                  label="exact")
        ax_r.set_title(title, fontsize=9)
        ax_r.set_xlabel("t")
        ax_r.set_ylabel("R")
        ax_u.set_xlabel("r")
        ax_u.set_ylabel(f"u at t = {t_last:g}")
        for ax in (ax_r, ax_u):
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7)
    return fig


def shape_figure(rows, times_count=4, figure_times=None):
    """``rows``: list of (title, RunFile); an overlay row is added for each scenario that
    ran with both solvers. ``figure_times`` maps a scenario name to the times to show
    (default: those of the run's stored scenario; none: ``times_count`` spread ones)."""
    figure_times = figure_times or {}
    by_scenario = defaultdict(dict)
    for _, run in rows:
        by_scenario[run.scenario.name][run.solver] = run
    overlays = [(name, pair) for name, pair in by_scenario.items() if len(pair) == 2]
    times_of = {}
    for name, pair in list(by_scenario.items()):
        runs = list(pair.values())
        common = matching_times(runs[0], runs[1]) if len(runs) == 2 else []
        if len(runs) == 2 and not common:  # no common time: no overlay, own times
            overlays = [(n, p) for n, p in overlays if n != name]
        wanted = list(figure_times.get(name, runs[0].scenario.figure_times))
        # a scenario shortened (run --t-end) to before the paper's last time: spread
        # over its own snapshots; a run that stopped early shows "not reached" panels
        reached = wanted and wanted[-1] <= runs[0].scenario.output.t_end * (1 + 1e-9)
        times_of[name] = (wanted if reached else
                          spread(common or [s.t for s in runs[0].snapshots], times_count))
    n_rows = len(rows) + len(overlays)
    n_cols = max(len(t) for t in times_of.values())
    if not overlays and n_rows > 1 and n_cols == 1:
        # one time per run (a series such as image_small_gam_old): side by side, as
        # the paper has them; axes[row, 0] is still run ``row``'s panel
        fig, axes = plt.subplots(1, n_rows, figsize=(3.4 * n_rows, 2.9), squeeze=False,
                                 constrained_layout=True)
        axes = axes.T
    else:
        fig, axes = plt.subplots(n_rows, n_cols, figsize=(2.5 * n_cols + 0.9, 2.5 * n_rows),
                                 squeeze=False, constrained_layout=True)
    for ax in axes.flat:
        ax.set_axis_off()
    frame = {}
    for name, pair in by_scenario.items():
        snaps = [s for run in pair.values() for s in run.nearest(times_of[name])]
        boxes = [box_of(run) for run in pair.values() if box_of(run)]
        frame[name] = (panels.limits(snaps, max(boxes) if boxes else None),
                       panels.u_range(snaps))
    for row, (title, run) in enumerate(rows):
        box = box_of(run)
        (xlim, ylim), (vmin, vmax) = frame[run.scenario.name]
        last = run.snapshots[-1].t
        image = None
        for col, t in enumerate(times_of[run.scenario.name]):
            ax = axes[row, col]
            if t > last and not same_time(last, t):  # the run stopped before t
                # the row's label is on a hidden axis when no panel is drawn: repeat it
                ax.text(0.5, 0.5, f"{title}\nt = {t:g}: not reached\n"
                        f"(the run ends at t = {last:g})", ha="center", va="center",
                        fontsize=8, transform=ax.transAxes)
                continue
            snap = run.nearest([t])[0]
            ax.set_axis_on()
            image = panels.draw_u(ax, snap, box, vmin, vmax)
            panels.finish_axis(ax, xlim, ylim, f"t = {snap.t:g}")
        axes[row, 0].set_ylabel(title, fontsize=8)
        if image is not None:
            fig.colorbar(image, ax=list(axes[row, :]), shrink=0.85, label="u")
    for k, (name, pair) in enumerate(overlays):
        row = len(rows) + k
        pf, pm = under_over(*pair.values())
        # only the times both runs stored: a run that stopped early has no later ones
        pairs = [(col, pf.nearest([t])[0], pm.nearest([t])[0])
                 for col, t in enumerate(times_of[name])]
        pairs = [(col, a, b) for col, a, b in pairs
                 if same_time(a.t, times_of[name][col]) and same_time(b.t, a.t)]
        if not pairs:
            continue
        box = box_of(pf)
        (xlim, ylim), _ = frame[name]
        for col, a, b in pairs:
            ax = axes[row, col]
            ax.set_axis_on()
            image = panels.draw_phi(ax, a, box)
            panels.draw_interface(ax, b, None, color="white", lw=1.0)
            panels.finish_axis(ax, xlim, ylim, f"t = {a.t:g}")
        axes[row, 0].set_ylabel(f"{name}\nphi, polygon (white)", fontsize=8)
        fig.colorbar(image, ax=list(axes[row, :]), shrink=0.85, label="phi")
    return fig


def figure_png(label, runs, out, figure_times=None):
    """Draw the figure ``label`` from its runs into ``out``; returns the PNG path.
    ``figure_times``: see :func:`shape_figure`."""
    if label in RADIAL:
        groups = defaultdict(list)
        for run in runs:
            groups[run.scenario.name.removesuffix("-consistent")].append(run)
        entries = [(name, group) for name, group in groups.items()]
        fig = radial_figure(entries)
    elif any(is_3d_run(run) for run in runs):
        from .figures3d import paper_figure

        fig = paper_figure([run for run in runs if is_3d_run(run)], figure_times)
    else:
        fig = shape_figure([(f"{run.scenario.name} ({run.solver})", run) for run in runs],
                           figure_times=figure_times)
    fig.suptitle(label, fontsize=11)
    slug = re.sub(r"[^A-Za-z0-9_-]+", "_", label).strip("_")  # "f:radial" -> "f_radial"
    return save(fig, Path(out) / f"{slug}.png", dpi=90)


def _parameters(scenario):
    m = scenario.model
    return (f"Q = {m['Q']:g}, &alpha; = {m['alpha']:g}, &beta; = {m['beta']:g}, "
            f"&gamma; = {m['gamma']:g}; initial {html.escape(scenario.initial['shape'])}")


def write_index(out, figures, quick):
    """``figures``: list of (label, png path, [PaperRun, ...]). Writes out/index.html."""
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>phasetumour: the "
             "paper's simulations</title><style>body{font-family:sans-serif;max-width:80em;"
             "margin:auto} img{max-width:100%} td,th{padding:2px 8px;text-align:left}"
             "</style></head><body>",
             "<h1>Eyles, King &amp; Styles: the numerical results, rerun</h1>",
             f"<p>{'Quick (coarse) settings.' if quick else 'Full settings.'} Made by "
             f"<code>python -m phasetumour paper{' --quick' if quick else ''}</code>.</p>"]
    for label, png, items in figures:
        parts.append(f"<h2>{html.escape(label)}</h2><img src='{Path(png).name}' "
                     f"alt='{html.escape(label)}'>")
        parts.append("<table><tr><th>scenario</th><th>solver</th><th>parameters</th>"
                     "<th>steps</th><th>time</th><th>ended</th></tr>")
        for item in items:
            sc = item.scenario
            parts.append(f"<tr><td title='{html.escape(sc.description)}'>"
                         f"{html.escape(sc.name)}</td><td>{item.solver}</td>"
                         f"<td>{_parameters(sc)}</td><td>{item.steps}</td>"
                         f"<td>{item.seconds:.0f} s</td><td>{html.escape(item.reason)}"
                         + "".join(f"<br><b>warning</b>: {html.escape(w)}"
                                   for w in item.warnings)
                         + "</td></tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    path = Path(out) / "index.html"
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


def draw_gallery(items, out, quick, log=print):
    """One PNG per figure label from the finished runs, then the index."""
    by_label = defaultdict(list)
    for item in items:
        # a refused run wrote nothing: a file there is from another call
        if item.path.is_file() and not item.reason.startswith("refused"):
            by_label[item.scenario.figure].append(item)
    figures = []
    for label, group in by_label.items():
        runs = []
        for item in group:
            try:
                run = read_run(item.path)
            except (OSError, ValueError, KeyError) as exc:  # held by another process
                log(f"{item.path}: not drawn ({unreadable(exc)})")
                continue
            item.warnings = get(run.solver).run_warnings(run.scenario, run.history)
            runs.append(run)
        runs = [r for r in runs if r.snapshots]
        if not runs:
            continue
        # the planned scenarios, not the files' own: a reused file may predate a change
        # to how the paper shows it
        png = figure_png(label, runs, out, {item.scenario.name: item.scenario.figure_times
                                            for item in group})
        log(f"wrote {png}")
        figures.append((label, png, group))
        by_solver = {run.solver: run for run in runs}
        pair = under_over(*by_solver.values()) if len(by_solver) == 2 else (None, None)
        if (label == meshes.SOURCE and None not in pair and draws_phi(pair[0])
                and matching_times(*pair)):
            fig = meshes.mesh_figure(*pair)
            fig.suptitle(f"{meshes.LABEL} (the runs of {label})", fontsize=11)
            png = save(fig, Path(out) / "f_meshes.png", dpi=90)
            log(f"wrote {png}")
            figures.append((meshes.LABEL, png, group))
    return write_index(out, figures, quick)
