"""Figures. Plotting lives here, apart from the solvers and the time loop."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
