r"""``python -m phasetumour compare A.h5 B.h5``: two runs of one scenario side by side.

The paper's bottom-row view: the interface of one run drawn over the phase field (or the
pressure) of the other at the times both stored, then the radius (circles) or the area of
both against time and the distance between the two interfaces,

.. math::
    d_H(\Gamma_A, \Gamma_B) = \max\Big(\sup_{a \in \Gamma_A} \operatorname{dist}(a, \Gamma_B),
    \sup_{b \in \Gamma_B} \operatorname{dist}(b, \Gamma_A)\Big),

the symmetric Hausdorff distance of the zero level set and the polygon, computed by
shapely on both curves densified to a quarter of their segment lengths.
"""

import matplotlib.pyplot as plt
import numpy as np
import shapely

from . import panels
from .figures import box_of, draws_phi, exact_radius, is_radial, spread, under_over


#: Two snapshot times are the same when they differ by at most this times max(1, |t|):
#: far below any time step, far above the round-off of summing steps.
SAME_TIME = 1e-6


def same_time(a, b):
    """Whether snapshot times ``a`` and ``b`` are the same (within :data:`SAME_TIME`)."""
    return abs(a - b) <= SAME_TIME * max(1.0, abs(b))


def matching_times(a, b):
    """Snapshot times of run ``a`` that run ``b`` also stored."""
    return [s.t for s in a.snapshots if any(same_time(s.t, r.t) for r in b.snapshots)]


def shown_times(a, b, times=None, shown=4):
    """The snapshot times both runs stored, and those to draw: up to ``shown`` of them
    spread out, or each of ``times`` moved to the nearest of them."""
    common = matching_times(a, b)
    if not common:
        raise ValueError("the two runs have no snapshot time in common")
    if times is None:
        return common, spread(common, shown)
    c = np.array(common)
    return common, sorted({float(c[np.argmin(np.abs(c - t))]) for t in times})


def hausdorff(lines_a, lines_b):
    """Symmetric Hausdorff distance between two sets of polylines."""
    if not lines_a or not lines_b:
        return float("nan")
    ma, mb = shapely.MultiLineString(lines_a), shapely.MultiLineString(lines_b)
    return float(shapely.hausdorff_distance(ma, mb, densify=0.25))


def distances(a, b, times):
    """Rows ``(t, area A, area B, Hausdorff distance)`` at the given common times."""
    box_a, box_b = box_of(a), box_of(b)
    rows = []
    for sa, sb in zip(a.nearest(times), b.nearest(times)):
        la, lb = panels.interface_lines(sa, box_a), panels.interface_lines(sb, box_b)
        rows.append((sa.t, np.interp(sa.t, a.history["t"], a.history["area"]),
                     np.interp(sb.t, b.history["t"], b.history["area"]), hausdorff(la, lb)))
    return rows


def compare_figure(a, b, times=None, shown=4):
    """Panels at up to ``shown`` common times (or ``times``), then the histories and the
    distance between the interfaces at every common time."""
    common, times = shown_times(a, b, times, shown)
    rows = distances(a, b, common)
    under, over = under_over(a, b)
    snaps_u, snaps_o = under.nearest(times), over.nearest(times)
    box_u, box_o = box_of(under), box_of(over)
    n = len(snaps_u)
    fig = plt.figure(figsize=(max(2.6 * n, 7.5) + 0.8, 6.2), constrained_layout=True)
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.1, 1])
    axes = np.atleast_1d(top.subplots(1, n))
    xlim, ylim = panels.limits(snaps_u + snaps_o, box_u if box_u else box_o)
    vmin, vmax = panels.u_range(snaps_u)
    for ax, su, so in zip(axes, snaps_u, snaps_o):
        if draws_phi(under):
            image = panels.draw_phi(ax, su, box_u)
        else:
            image = panels.draw_u(ax, su, box_u, vmin, vmax)
        panels.draw_interface(ax, so, box_o, color="gold", lw=1.2, label=over.solver)
        panels.finish_axis(ax, xlim, ylim, f"t = {su.t:g}")
    top.colorbar(image, ax=list(axes), shrink=0.85,
                 label="phi" if draws_phi(under) else "u")
    axes[0].legend(loc="lower left", fontsize=7, framealpha=0.8)
    top.suptitle(f"{under.name} ({under.solver}, black) and {over.name} "
                 f"({over.solver}, gold)", fontsize=10)

    ax_h, ax_d = bottom.subplots(1, 2)
    key = "radius" if is_radial(a.scenario) else "area"
    for run in (a, b):
        ax_h.plot(run.history["t"], run.history[key], label=f"{run.name} ({run.solver})")
    if key == "radius":
        t = a.history["t"]
        ax_h.plot(t, exact_radius(a.scenario, t), "k--", lw=1, label="exact")
    ax_h.set_xlabel("t")
    ax_h.set_ylabel(key)
    ax_h.legend(fontsize=7)
    r = np.array(rows)
    ax_d.plot(r[:, 0], r[:, 3], "o-", ms=3)
    ax_d.set_xlabel("t")
    ax_d.set_ylabel("Hausdorff distance of the interfaces")
    for ax in (ax_h, ax_d):
        ax.grid(True, alpha=0.3)
    return fig, rows


def format_rows(a, b, rows):
    lines = [f"{'t':>8} {'area A':>14} {'area B':>14} {'(A - B) / B':>12} {'Hausdorff':>10}"
             f"    A = {a.name} ({a.solver}), B = {b.name} ({b.solver})"]
    for t, area_a, area_b, d in rows:
        lines.append(f"{t:>8g} {area_a:>14.6g} {area_b:>14.6g} "
                     f"{(area_a - area_b) / area_b:>+12.2%} {d:>10.4g}")
    return "\n".join(lines)
