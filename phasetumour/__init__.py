r"""phasetumour: diffuse-interface simulation of the Eyles-King-Styles tissue-growth model.

The tissue :math:`\Omega(t)` carries a pressure :math:`u` with :math:`\Delta u = 1` in
:math:`\Omega`, :math:`\partial_\nu u + u/\alpha + \beta\kappa = Q` on :math:`\Gamma = \partial\Omega`,
and its boundary moves with normal velocity :math:`V = u/\alpha + (\beta+\gamma)\kappa`.
"""

__version__ = "0.1.0"
