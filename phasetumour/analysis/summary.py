"""One row of descriptors per run file: the shape at the end, its extremes over time,
and the label (:mod:`.labels`)."""

import math

from ..core.runfile import read_run
from .fronts import region
from .labels import label
from .morphology import describe

__all__ = ["DESCRIPTORS", "describe_run", "shapes_of"]

#: The columns :func:`describe_run` gives, in order.
DESCRIPTORS = (
    "t_final", "snapshots", "area", "perimeter", "isoperimetric", "aspect", "lobes",
    "mode", "mode_amplitude", "components", "holes", "radius", "area_initial",
    "radius_initial", "aspect_initial", "lobes_initial", "area_min", "area_max",
    "isoperimetric_min", "isoperimetric_max", "aspect_max", "components_max", "holes_max",
    "label",
)


def shapes_of(run):
    """``(t, Shape)`` of every complete snapshot of a read run file."""
    return [(snap.t, describe(region(run, snap))) for snap in run.snapshots]


def describe_run(path):
    """The descriptors of the run file ``path`` as a dict with the keys
    :data:`DESCRIPTORS` (the last complete snapshot is the end: for a run its solver
    stopped, the last good state)."""
    run = read_run(path)
    timed = shapes_of(run)
    if not timed:
        return {key: float("nan") for key in DESCRIPTORS} | {"snapshots": 0, "label": ""}
    shapes = [s for _, s in timed]
    first, last = shapes[0], shapes[-1]
    row = {"t_final": timed[-1][0], "snapshots": len(shapes)}
    row |= {k: v for k, v in last.as_dict().items()}
    row["radius"] = math.sqrt(last.area / math.pi)
    # the ratios of an empty region are nan: extremes over the snapshots that hold tissue
    held = [s for s in shapes if s.components] or [first]
    row |= {"area_initial": first.area, "radius_initial": math.sqrt(first.area / math.pi),
            "aspect_initial": first.aspect, "lobes_initial": first.lobes,
            "area_min": min(s.area for s in shapes), "area_max": max(s.area for s in shapes),
            "isoperimetric_min": min(s.isoperimetric for s in held),
            "isoperimetric_max": max(s.isoperimetric for s in held),
            "aspect_max": max(s.aspect for s in held),
            "components_max": max(s.components for s in shapes),
            "holes_max": max(s.holes for s in shapes), "label": label(shapes)}
    return {key: row[key] for key in DESCRIPTORS}
