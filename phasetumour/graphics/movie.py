"""``python -m phasetumour movie FILE.h5``: every snapshot of a run as one frame.

Each frame shows one snapshot: the pressure, and beside it the phase field for the
diffuse-interface solver, with colour range and axis limits fixed over the whole run,
so that growth is seen, not rescaled away. A frame of a 3D run holds the four panels
of a column of :mod:`.figures3d` side by side, its surfaces traced coarser than in
``plot`` (:data:`MOVIE_CELLS`) so that a long run stays affordable. The movie is an MP4
when ffmpeg is on the machine and an animated GIF (Pillow, a matplotlib dependency)
otherwise or on request.
"""

import shutil

import matplotlib.pyplot as plt
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from . import panels
from .figures import box_of, draws_phi, is_3d_run

#: Finest cells across the band that a 3D frame's surface resolves (see
#: :data:`.surfaces.DRAWN_CELLS`): a quarter of the triangles of ``plot``'s.
MOVIE_CELLS = 32


def movie_format(fmt=None):
    """``fmt``, by default MP4 when ffmpeg is on the PATH and GIF otherwise.

    Raises
    ------
    ValueError
        For an MP4 without ffmpeg.
    """
    fmt = fmt or ("mp4" if shutil.which("ffmpeg") else "gif")
    if fmt == "mp4" and not shutil.which("ffmpeg"):
        raise ValueError("an MP4 needs ffmpeg on the PATH; use --format gif")
    return fmt


def write_movie(run, path, fmt=None, fps=8, dpi=80, grid=False, progress=None):
    """Write the movie of ``run`` to ``path``; returns ``(path, frames)``.

    Parameters
    ----------
    run : phasetumour.core.runfile.RunFile
    path : str or Path
    fmt : {"gif", "mp4"}, optional
        Default and check: :func:`movie_format`.
    progress : callable, optional
        Called with no argument after each frame (a progress bar's ``update``).
    """
    fmt = movie_format(fmt)
    if is_3d_run(run):
        fig, draw = _solid_frames(run, grid, progress)
    else:
        fig, draw = _plane_frames(run, grid, progress)
    animation = FuncAnimation(fig, draw, frames=len(run.snapshots), init_func=lambda: [],
                              blit=False, repeat=False)
    writer = FFMpegWriter(fps=fps) if fmt == "mp4" else PillowWriter(fps=fps)
    animation.save(str(path), writer=writer, dpi=dpi)
    plt.close(fig)
    return path, len(run.snapshots)


def _plane_frames(run, grid, progress):
    """The figure of a 2D run's frames and the function drawing frame ``k``."""
    snaps, box = run.snapshots, box_of(run)
    rows = 2 if draws_phi(run) else 1
    fig, axes = plt.subplots(1, rows, figsize=(3.6 * rows + 0.6, 3.6), squeeze=False,
                             constrained_layout=True)
    axes = axes[0]
    xlim, ylim = panels.limits(snaps, box)
    vmin, vmax = panels.u_range(snaps)

    scale = ScalarMappable(Normalize(vmin, vmax), cmap=panels.U_CMAP)
    fig.colorbar(scale, ax=axes[0], shrink=0.85, label="u")
    fig.suptitle(f"{run.name} ({run.solver})", fontsize=10)

    def draw(k):
        for ax in axes:
            ax.clear()
        snap = snaps[k]
        panels.draw_u(axes[0], snap, box, vmin, vmax, grid)
        panels.finish_axis(axes[0], xlim, ylim, f"u, t = {snap.t:g}")
        if rows == 2:
            panels.draw_phi(axes[1], snap, box, grid)
            panels.finish_axis(axes[1], xlim, ylim, f"phi, t = {snap.t:g}")
        if progress is not None:
            progress()
        return []

    return fig, draw


def _solid_frames(run, grid, progress):
    """The figure of a 3D run's frames (a row of :mod:`.figures3d`'s four panels) and
    the function drawing frame ``k``."""
    from .figures3d import draw_column, frame

    snaps, box = run.snapshots, box_of(run)
    fig = plt.figure(figsize=(12.5, 3.4), constrained_layout=True)
    grid_spec = fig.add_gridspec(1, 4)
    axes = [fig.add_subplot(grid_spec[0, k], projection="3d" if k < 2 else None)
            for k in range(4)]
    shared = frame(snaps, box, MOVIE_CELLS)
    vmin, vmax = shared[3]
    scale = ScalarMappable(Normalize(vmin, vmax), cmap=panels.U_CMAP)
    fig.colorbar(scale, ax=axes[3], shrink=0.85, label="u")
    fig.suptitle(f"{run.name} ({run.solver})", fontsize=10)

    def draw(k):
        for ax in axes:
            ax.clear()
        draw_column(axes, snaps[k], shared[0][k], shared, box, grid)
        if progress is not None:
            progress()
        return []

    return fig, draw
