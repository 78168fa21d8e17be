"""Shape analysis of finished runs: the region a snapshot holds (:mod:`.fronts`), its
descriptors (:mod:`.morphology`), the label of a run (:mod:`.labels`), one row per run
file (:mod:`.summary`) and the linear-stability prediction it is held against
(:mod:`.stability`).

Everything here reads run files or takes polygons; nothing runs a solver, so the labels
can be tested on shapes made for the purpose.
"""
