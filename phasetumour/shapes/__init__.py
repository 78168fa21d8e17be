r"""Initial shapes :math:`\Gamma(0)`: signed distance, closest-point curvature, polygons.

Conventions (docs/design.md §1.2): the signed distance :math:`d` is **positive inside**, and the
curvature is :math:`\kappa = -1/R` on a circle of radius :math:`R`, i.e. negative where
the curve is convex as seen from inside. For a counter-clockwise parametrisation
:math:`X(t)`

.. math::

    \kappa = -\frac{x' y'' - y' x''}{|X'|^3}.

All point queries are vectorised: ``x`` and ``y`` may be arrays of any (broadcastable)
shape and the result has the broadcast shape.

This package is a leaf (numpy and scipy only) so the front-tracking solver can use it.
"""

from __future__ import annotations

from .base import ParametricShape, Shape
from .circles import Circles
from .ellipse import Circle, Ellipse
from .polar import PerturbedEllipse, Polar
from .solids import Ellipsoid, Solid, Sphere, Spheres

__all__ = [
    "Shape",
    "ParametricShape",
    "Circle",
    "Ellipse",
    "Circles",
    "Polar",
    "PerturbedEllipse",
    "Solid",
    "Sphere",
    "Ellipsoid",
    "Spheres",
    "make_shape",
]


def make_shape(initial: dict) -> Shape:
    """Build the initial shape from a scenario's ``[initial]`` table.

    Parameters
    ----------
    initial : dict
        ``{"shape": name, ...}`` with name one of ``"circle"`` (radius, center),
        ``"ellipse"`` (semi_axes, center), ``"circles"`` (centers, radii), ``"polar"``
        (radius, center, modes) or ``"perturbed-ellipse"`` (semi_axes, center,
        amplitude, mode); in 3D ``"sphere"`` (radius, center), ``"ellipsoid"``
        (semi_axes, center) or ``"spheres"`` (centers, radii). ``center`` defaults to
        the origin. The table is assumed validated.

    Returns
    -------
    Shape

    Raises
    ------
    ValueError
        For an unknown shape name.
    """
    name = initial.get("shape")
    center = initial.get("center", (0.0, 0.0))
    if name == "circle":
        return Circle(initial["radius"], center)
    if name == "ellipse":
        return Ellipse(initial["semi_axes"], center)
    if name == "circles":
        return Circles(initial["centers"], initial["radii"])
    if name == "polar":
        return Polar(initial["radius"], center, initial.get("modes", ()))
    if name == "sphere":
        return Sphere(initial["radius"], initial.get("center", (0.0, 0.0, 0.0)))
    if name == "ellipsoid":
        return Ellipsoid(initial["semi_axes"], initial.get("center", (0.0, 0.0, 0.0)))
    if name == "spheres":
        return Spheres(initial["centers"], initial["radii"])
    if name == "perturbed-ellipse":
        return PerturbedEllipse(initial["semi_axes"], center, initial["amplitude"],
                                initial["mode"])
    raise ValueError(f"unknown initial shape {name!r}; expected one of 'circle', "
                     "'ellipse', 'circles', 'polar', 'perturbed-ellipse', "
                     "'sphere', 'ellipsoid', 'spheres'")
