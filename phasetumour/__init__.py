r"""phasetumour: diffuse-interface simulation of the Eyles-King-Styles tissue-growth model.

The tissue :math:`\Omega(t)` carries a pressure :math:`u` with :math:`\Delta u = 1` in
:math:`\Omega`, :math:`\partial_\nu u + u/\alpha + \beta\kappa = Q` on :math:`\Gamma = \partial\Omega`,
and its boundary moves with normal velocity :math:`V = u/\alpha + (\beta+\gamma)\kappa`.
"""

import os

# The solvers make many small BLAS calls (CG dot products, the coarsest AMG solve);
# threaded BLAS only adds synchronisation to those, and on a loaded two-core machine
# it made a run six times slower (measured: 20 steps of the merging demo in 31.7 s
# against 5.1 s). A user who sets the variable keeps their choice.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

__version__ = "0.3.0"
