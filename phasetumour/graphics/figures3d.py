r"""Figures of a 3D run (``plot``, ``paper``), laid out as the paper's ``fig_phase_3d``: a
column per time, and in it the zero surface of :math:`\varphi` seen down the x axis and
down the y axis, the zero contour on the plane :math:`z = 0`, and the pressure
:math:`\tilde u` on that plane with a colour bar.

Axis limits and the colour range are common to all columns, so that growth is seen and
not rescaled away; the surfaces are traced with marching cubes' step chosen for drawing
(:func:`.surfaces.drawing_step`).
"""

import matplotlib.pyplot as plt

from . import panels, surfaces
from .compare import same_time
from .figures import box_of, default_times, is_3d_run, spread

__all__ = ["ROWS", "is_3d_run", "frame", "draw_column", "column_axes", "solid_figure",
           "paper_figure"]

#: Rows of a column, top to bottom.
ROWS = ("down x", "down y", "z = 0", "u on z = 0")


def frame(snaps, box, cells=surfaces.DRAWN_CELLS):
    """What the columns share: the surfaces to draw (one per snapshot), the limits of the
    3D views and of the sections, and the pressure's colour range on the sections."""
    drawn = [surfaces.surface(s, box, surfaces.drawing_step(s, box, cells)) for s in snaps]
    cuts = [surfaces.section(s) for s in snaps]
    return (drawn, surfaces.cube_limits(drawn, box), panels.limits(cuts, box),
            panels.u_range(cuts))


def draw_column(axes, snap, surf, shared, box, grid=False):
    """The four panels of one snapshot on ``axes`` (two 3D axes, two 2D axes); returns
    the pressure image for a colour bar."""
    _, cube, (xlim, ylim), (vmin, vmax) = shared
    cut = surfaces.section(snap)
    surfaces.draw_surface(axes[0], surf, "x", cube, f"down x, t = {snap.t:g}")
    surfaces.draw_surface(axes[1], surf, "y", cube, f"down y, t = {snap.t:g}")
    surfaces.draw_section(axes[2], cut, box, xlim, ylim, f"z = 0, t = {snap.t:g}", grid)
    return surfaces.draw_u_section(axes[3], cut, box, vmin, vmax, xlim, ylim,
                                   f"u on z = 0, t = {snap.t:g}", grid)


def column_axes(fig, n_cols):
    """One list of four axes per column, the first two 3D."""
    grid = fig.add_gridspec(len(ROWS), n_cols)
    return [[fig.add_subplot(grid[row, col], projection="3d" if row < 2 else None)
             for row in range(len(ROWS))] for col in range(n_cols)]


def _size(n_cols, n_runs=1):
    return (2.7 * n_cols + 0.9, 2.7 * len(ROWS) * n_runs)


def solid_figure(run, times=None, grid=False, missing=(), fig=None):
    """The figure of ``run`` at ``times`` (the nearest stored snapshots; by default four
    spread over the run), then a "not reached" column for each of ``missing`` (times
    after a stopped run's last snapshot, as the 2D gallery shows them); drawn into
    ``fig`` (a figure or subfigure) when given."""
    times = default_times(run) if times is None else list(times)
    box = box_of(run)
    snaps = run.nearest(times) if times else []
    n_cols = max(len(snaps) + len(missing), 1)
    if fig is None:
        fig = plt.figure(figsize=_size(n_cols), constrained_layout=True)
    columns = column_axes(fig, n_cols)
    image = None
    if snaps:
        shared = frame(snaps, box)
        for col, (snap, surf) in enumerate(zip(snaps, shared[0])):
            image = draw_column(columns[col], snap, surf, shared, box, grid)
    last = run.snapshots[-1].t
    for column, t in zip(columns[len(snaps):], missing):
        for ax in column:
            ax.set_axis_off()
        column[0].text2D(0.5, 0.5, f"t = {t:g}: not reached\n(the run ends at t = {last:g})",
                         ha="center", va="center", fontsize=8, transform=column[0].transAxes)
    if image is not None:
        fig.colorbar(image, ax=[column[3] for column in columns], shrink=0.85, label="u")
    fig.suptitle(f"{run.name} ({run.solver})", fontsize=10)
    return fig


def paper_figure(runs, figure_times=None, times_count=3):
    """The gallery's figure of a 3D scenario (``paper``): :func:`solid_figure` of its
    run at the paper's times, ``figure_times[name]`` or else the stored scenario's
    ``figure_times``; spread over the run's own snapshots when the scenario ends before
    the last of them (``--quick``, ``--t-end``), as the 2D gallery does, and "not
    reached" for those after a stopped run's end. Several runs (the phase field's and the
    parametric solver's) are stacked, four rows each, in the order given."""
    plans = []
    for run in runs:
        wanted = list((figure_times or {}).get(run.name, run.scenario.figure_times))
        if not (wanted and wanted[-1] <= run.scenario.output.t_end * (1 + 1e-9)):
            wanted = spread([s.t for s in run.snapshots], times_count)
        last = run.snapshots[-1].t
        missing = [t for t in wanted if t > last and not same_time(last, t)]
        plans.append((run, [t for t in wanted if t not in missing], missing))
    if len(plans) == 1:
        run, times, missing = plans[0]
        return solid_figure(run, times, missing=missing)
    n_cols = max(max(len(times) + len(missing), 1) for _, times, missing in plans)
    fig = plt.figure(figsize=_size(n_cols, len(plans)), constrained_layout=True)
    for sub, (run, times, missing) in zip(fig.subfigures(len(plans), 1), plans):
        solid_figure(run, times, missing=missing, fig=sub)
    return fig
