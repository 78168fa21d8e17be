"""Figures of one run (``python -m phasetumour plot``: snapshots and histories) and of an
epsilon study (``converge``)."""

import matplotlib.pyplot as plt
import numpy as np

from ..core.model import Model, radial_radius, sphere_radius
from ..core.solvers import get
from . import panels


def box_of(run):
    """Half-width of the square the run's solver computes on, or None when its domain
    follows the front."""
    return get(run.solver).domain_of(run.scenario)


def draws_phi(run):
    """Whether the run's solver has a phase field to draw (under the other's interface)."""
    return "phi" in get(run.solver).drawn


def under_over(a, b):
    """The two runs ordered so that the one with a phase field, if any, lies under."""
    return (a, b) if draws_phi(a) or not draws_phi(b) else (b, a)


def spread(times, count=4):
    """Up to ``count`` of ``times``: those nearest to an even spread from the first to the
    last, both included, in order and without repeats."""
    t = np.asarray(times, dtype=float)
    picks = [int(np.argmin(np.abs(t - target)))
             for target in np.linspace(t[0], t[-1], min(count, t.size))]
    return [float(t[k]) for k in sorted(set(picks))]


def default_times(run, count=4):
    """``count`` snapshot times spread evenly over the run, first and last included."""
    return spread([s.t for s in run.snapshots], count)


def snapshot_figure(run, times=None, grid=False):
    """A column per snapshot: the pressure (with colour bar), and for the phase field the
    phase field in red and blue below it."""
    snaps = run.nearest(default_times(run) if times is None else times)
    box = box_of(run)
    rows = 2 if draws_phi(run) else 1
    fig, axes = plt.subplots(rows, len(snaps), figsize=(2.6 * len(snaps) + 0.8, 2.6 * rows),
                             squeeze=False, constrained_layout=True)
    xlim, ylim = panels.limits(snaps, box)
    vmin, vmax = panels.u_range(snaps)
    for k, snap in enumerate(snaps):
        image = panels.draw_u(axes[0, k], snap, box, vmin, vmax, grid)
        panels.finish_axis(axes[0, k], xlim, ylim, f"u, t = {snap.t:g}")
        if rows == 2:
            phi_image = panels.draw_phi(axes[1, k], snap, box, grid)
            panels.finish_axis(axes[1, k], xlim, ylim, f"phi, t = {snap.t:g}")
    fig.colorbar(image, ax=axes[0, :], shrink=0.9, label="u")
    if rows == 2:
        fig.colorbar(phi_image, ax=axes[1, :], shrink=0.9, label="phi")
    fig.suptitle(f"{run.name} ({run.solver})", fontsize=10)
    return fig


def is_3d_run(run):
    """Whether a run file holds an octree run: its snapshots have the centres ``z``."""
    return bool(run.snapshots) and "z" in run.snapshots[0].arrays


def is_radial(scenario):
    return scenario.initial.get("shape") == "circle"


def is_spherical(scenario):
    return scenario.initial.get("shape") == "sphere"


def exact_radius(scenario, t):
    """The radius of the model's circle (``reqn``, or its ODE for gamma > 0) at times t."""
    return radial_radius(t, scenario.initial["radius"], Model(**scenario.model))


def history_figure(run):
    """Radius against time (with the exact radial curve for a circle or a sphere), area
    and perimeter; in 3D the volume, the surface area and the radius of the sphere of
    equal volume (the stepper's history columns ``area``, ``perimeter``, ``radius``)."""
    h, sc = run.history, run.scenario
    t = h["t"]
    solid = is_3d_run(run)
    fig, (ax_r, ax_a) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    ax_r.plot(t, h["radius"], label=run.solver)
    if solid and is_spherical(sc):
        exact = sphere_radius(t, sc.initial["radius"], Model(**sc.model))
        ax_r.plot(t, exact, "k--", lw=1, label="exact R(t)")
    elif not solid and is_radial(sc):
        ax_r.plot(t, exact_radius(sc, t), "k--", lw=1, label="exact R(t)")
    ax_r.set_xlabel("t")
    ax_r.set_ylabel(r"radius $(3|\Omega|/4\pi)^{1/3}$" if solid
                    else r"radius $\sqrt{|\Omega|/\pi}$")
    ax_r.legend(fontsize=8)
    ax_a.plot(t, h["area"], label="volume" if solid else "area")
    ax_a.plot(t, h["perimeter"], label="surface area" if solid else "perimeter")
    ax_a.set_xlabel("t")
    ax_a.legend(fontsize=8)
    for ax in (ax_r, ax_a):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{run.name} ({run.solver})", fontsize=10)
    return fig


def save(fig, path, dpi=110):
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def convergence_plot(name, table, label, path):
    """Log-log plot of the error against epsilon, one line per coupling."""
    fig, ax = plt.subplots(figsize=(5, 4), constrained_layout=True)
    for coupling, rows in table.items():
        eps = np.array([r[0] for r in rows])
        err = np.array([r[4] for r in rows])
        ax.loglog(eps, err, "o-", label=coupling)
        if len(eps) > 1:
            ref = err[0] * (eps / eps[0])
            ax.loglog(eps, ref, ":", color="grey", lw=1)
    ax.set_xlabel(r"$\varepsilon$")
    ax.set_ylabel(label)
    ax.set_title(f"{name}: error against $\\varepsilon$ (dotted: order 1)")
    ax.legend(title="coupling")
    ax.grid(True, which="both", alpha=0.3)
    return save(fig, path, dpi=120)
