"""The morphology label of a run, from the :class:`~.morphology.Shape` of its snapshots.

The first rule that holds names the run (docs/design.md §10.2 states the same):

1. ``shrinking``: the region at the end is empty, or its area is below
   :data:`SHRINK` times the initial area;
2. ``merged``: the number of components fell during the run (some joined), or the end
   has more holes than the start (arms that met enclosed one);
3. ``tip-splitting``: the end has at least :data:`LOBES` lobes;
4. ``elongating``: the end has aspect ratio at least :data:`ASPECT`;
5. ``round``: otherwise.
"""

import math

__all__ = ["LABELS", "SHRINK", "LOBES", "ASPECT", "label"]

LABELS = ("round", "elongating", "tip-splitting", "merged", "shrinking")
#: End area below this fraction of the initial area: the tissue is shrinking.
SHRINK = 0.8
#: Lobes at the end from which a front has split its tips.
LOBES = 3
#: Aspect ratio at the end from which a shape is elongated (an ellipse of semi-axes 1.3:1).
ASPECT = 1.3


def label(shapes):
    """The label of a run whose snapshots have the descriptors ``shapes`` (in time order,
    the first the initial state)."""
    if not shapes:
        raise ValueError("a run without snapshots has no label")
    first, last = shapes[0], shapes[-1]
    if last.components == 0 or last.area < SHRINK * first.area:
        return "shrinking"
    if max(s.components for s in shapes) > last.components or last.holes > first.holes:
        return "merged"
    if last.lobes >= LOBES:
        return "tip-splitting"
    if not math.isnan(last.aspect) and last.aspect >= ASPECT:
        return "elongating"
    return "round"
