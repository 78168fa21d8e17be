"""Checks of a finished run against the conditions its scheme needs, from its history."""

import numpy as np

from ..core.model import Model
from .couplings import coupling


def warnings(scenario, history):
    """One-line warnings about a finished run from its history (a dict of arrays).

    The only one so far: with the paper's coupling, the pressure fell below
    :attr:`~phasetumour.diffuse.allen_cahn.AllenCahn.bulk_bound` where phi = 1, so from then on
    phi left 1 inside the tissue and the run no longer approximates the model.
    """
    if "u_min" not in history:
        return []
    model, pf = Model(**scenario.model), scenario.phase_field
    bound = coupling(pf.coupling).bulk_bound(model.alpha, model.b, pf.epsilon)
    below = np.flatnonzero(history["u_min"] < bound)
    if below.size == 0:
        return []
    return [f"from t = {history['t'][below[0]]:g} the pressure where phi = 1 fell below "
            f"-4 alpha (beta + gamma) / (pi epsilon) = {bound:.4g} (to "
            f"{np.nanmin(history['u_min']):.4g}), where the paper coupling lets phi leave 1 "
            "inside the tissue; use coupling = \"consistent\" or a smaller epsilon"]
