"""Pictures of run files: snapshot panels, histories, comparisons, movies, the gallery.

Everything here reads run files (:mod:`phasetumour.core.runfile`) and never touches a solver, so a
picture can be remade from a file alone. matplotlib runs headless (Agg).
"""

import matplotlib

matplotlib.use("Agg")
