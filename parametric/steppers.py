"""The parametric solver's stepper for a shape of either dimension: the polygon's in 2D
(:class:`parametric.simulation.ParametricStepper`), the triangulated surface's in 3D
(:class:`parametric.simulation3d.SurfaceStepper`). One registration, ``"parametric"``,
serves both; the shape says which (``shape.dim``, 3 for the solids)."""


def make(model, shape, config):
    """The stepper for ``shape``'s dimension, as ``Solver.make_stepper`` calls it."""
    if getattr(shape, "dim", 2) == 3:
        from .simulation3d import SurfaceStepper

        return SurfaceStepper(model, shape, config)
    from .simulation import ParametricStepper

    return ParametricStepper(model, shape, config)
